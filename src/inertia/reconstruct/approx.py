"""An approximate neighbour search for databases beyond one machine's exact search (issue 20, item 4): a FAISS
inverted-file index (``IndexIVFFlat``, the ``ann`` extra) over an embedding of the features returns a candidate set,
which is re-ranked by the thesis's distance (eqs. 5.22-5.29) and weighted by eq. 5.30.

The embedding of a row (float32, ``4 (B - 1) + C(B, 2) + (B - 1)`` values): its relative orientations made
sign-unique (``w >= 0``: ``q`` and ``-q`` are one orientation), its relative ranges (m) and its own relative heights
(m, eq. 5.26 with the row's own pelvis orientation, which only its tilt changes: the yaw does not move ``e_zᵀR``);
the query embeds its measured relative orientations, ranges and heights the same way. Each block is divided by the
largest distance between 20,000 random pairs of rows (seeded; near the top of the ranking eq. 5.29 is about
``Σ_X γ^X d^X / max d^X``, a sum of the features normalised by their maxima) and multiplied by ``weights``
(default RO 0.125, RR 1, RH 1: chosen on an inner split of the training rows only, the walking family's frames as
queries against the greeting, raising, fighting and dancing rows, by the share of the exact 33 neighbours among
1,024 embedding neighbours: 0.53 with equal weights, 0.74 at RO 0.25, 0.85 at 0.125, 0.84 at 0.0625; the held-out
running queries of the docs were not used). The index holds
all three blocks whatever ``γ`` is; a feature with ``γ = 0`` still steers the candidates (not the re-ranking).

**The bound replacing eq. 5.28's normalisation.** Eq. 5.28 needs ``max_n d_n^X`` over all ``N`` rows, i.e. the full
pass this search avoids. It is replaced by an upper bound ``U^X >= max_n d_n^X`` known without that pass:
``U^RO = π`` (the largest rotation angle, eq. 5.23), ``U^RR = |r| + max_n |r_n|`` and
``U^RH = |h| + max_n (Σ_j |c_n^j - c_n^~|²)^½`` (triangle inequality; ``|e_zᵀR c| <= |c|``), the maxima over rows
stored when the index is built. Re-ranking then uses ``t_n^X = U^X - d_n^X`` (``> 0``) in eq. 5.29; the sums
``S^X`` are per-query constants that change neither the ranking nor eq. 5.30's weights and are left out, so the
returned distances are eq. 5.29's minus ``Σ γ^X log S^X``. The effect of the bound and of the candidate set is
measured against the exact search in ``docs/reconstruct.md`` (recall of the exact 33 neighbours, e^P, e^O).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from inertia.core import rotations as rot
from inertia.core.errors import ValidationError
from inertia.reconstruct._search import weights_over_k
from inertia.reconstruct.database import ShapeDatabase
from inertia.reconstruct.features import Features

__all__ = ["ApproxPrepared", "ApproxSearch", "have_faiss"]


def have_faiss() -> bool:
    """Whether ``faiss`` (the ``ann`` extra) is importable."""
    try:
        import faiss  # noqa: F401
    except ImportError:
        return False
    return True


def _faiss() -> Any:
    try:
        import faiss
    except ImportError:
        raise ValidationError("the approximate search needs faiss: pip install 'inertia[ann]'") from None
    return faiss


@dataclass(frozen=True, eq=False)
class ApproxPrepared:
    """The index and what re-ranking reads: ``ro`` ``(N, B - 1, 4)``, ``rr`` ``(N, C(B, 2))`` m, ``c``
    ``(N, B - 1, 3)`` m (float32), the block scales and the stored maxima of the bound."""

    sensors: tuple[str, ...]
    index: Any
    ro: NDArray[np.float32]
    rr: NDArray[np.float32]
    c: NDArray[np.float32]
    scale: NDArray[np.float64]
    max_rr: float
    max_c: float

    @property
    def n_rows(self) -> int:
        return int(self.rr.shape[0])

    @property
    def nbytes(self) -> int:
        """Bytes of the index's vectors and of the re-ranking arrays."""
        return int(self.ro.nbytes + self.rr.nbytes + self.c.nbytes + self.n_rows * 4 * self.index.d)


def _embed(ro: NDArray, rr: NDArray, h: NDArray, scale: NDArray) -> NDArray[np.float32]:
    sign = np.where(ro[..., :1] < 0, -1.0, 1.0)
    n = ro.shape[0]
    return np.ascontiguousarray(np.concatenate([(ro * sign).reshape(n, -1) * scale[0], rr * scale[1], h * scale[2]],
                                               axis=1), dtype=np.float32)


def _own_heights(absolute: NDArray, c: NDArray) -> NDArray[np.float64]:
    z = rot.to_matrix(absolute)[:, 2, :]
    return np.einsum("nd,njd->nj", z, c)


class ApproxSearch:
    """FAISS candidates, re-ranked exactly with the bound of the module docstring; a
    :class:`~inertia.reconstruct._search.NeighbourSearch`.

    Parameters
    ----------
    n_candidates : rows the index returns per query (re-ranked by eqs. 5.22-5.29).
    nlist : inverted lists (default ``4 √N`` within 64-16384).
    nprobe : lists searched per query.
    seed : seed of the training sample and of the block scales.
    threads : FAISS (OpenMP) threads (default: FAISS's own).
    weights : multipliers of the RO, RR and RH blocks of the embedding (module docstring).
    """

    def __init__(self, n_candidates: int = 1024, nlist: int | None = None, nprobe: int = 32, seed: int = 0,
                 threads: int | None = None, weights: tuple[float, float, float] = (0.125, 1.0, 1.0)) -> None:
        self.n_candidates = n_candidates
        self.weights = weights
        self.nlist = nlist
        self.nprobe = nprobe
        self.seed = seed
        self.threads = threads

    def _check(self) -> None:
        for name in ("n_candidates", "nprobe"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValidationError(f"{name} must be a positive integer, got {v!r}")

    def prepare(self, db: ShapeDatabase, sensors: Sequence[str]) -> ApproxPrepared:
        ro = db.feature_ro(sensors)
        rr = db.feature_rr(sensors)
        c = db.relative_sensor_positions(sensors)
        return self.prepare_arrays(sensors, ro, rr, c, _own_heights(db.absolute, c))

    def prepare_arrays(self, sensors: Sequence[str], ro: NDArray[np.float32], rr: NDArray[np.float32],
                       c: NDArray[np.float32], h: NDArray) -> ApproxPrepared:
        """The index from the feature arrays of ``N`` rows: ``ro`` ``(N, B - 1, 4)``, ``rr`` ``(N, C(B, 2))`` m,
        ``c`` ``(N, B - 1, 3)`` m (kept as float32: float32 arrays, views included, are not copied) and the rows'
        own relative heights ``h`` ``(N, B - 1)`` m (used for the embedding only); rows are embedded and added
        500,000 at a time, so this needs no float64 copy of all ``N`` rows (the path for 10 M rows)."""
        self._check()
        faiss = _faiss()
        if self.threads is not None:
            faiss.omp_set_num_threads(self.threads)
        n = rr.shape[0]
        rng = np.random.default_rng(self.seed)
        a, b = rng.integers(0, n, (2, min(n, 20000)))
        ra, rb = ro[a].astype(np.float64), ro[b].astype(np.float64)
        sign = np.sign(np.sum(ra * rb, axis=-1, keepdims=True))
        top = [np.sqrt(np.sum((ra - sign * rb) ** 2, axis=(1, 2))).max(),
               np.linalg.norm(rr[a].astype(np.float64) - rr[b], axis=1).max(),
               np.linalg.norm(h[a].astype(np.float64) - h[b], axis=1).max()]
        w = np.asarray(self.weights, dtype=float)
        if w.shape != (3,) or not np.all(w > 0):
            raise ValidationError(f"weights must be three positive numbers (RO, RR, RH), got {self.weights!r}")
        scale = w / np.maximum(np.array(top), 1e-9)
        nlist = self.nlist or int(np.clip(4 * np.sqrt(n), 64, 16384))
        nlist = max(1, min(nlist, n // 39))  # FAISS wants >= 39 training points per list
        dim = ro.shape[1] * 4 + rr.shape[1] + h.shape[1]
        quant = faiss.IndexFlatL2(dim)
        index = faiss.IndexIVFFlat(quant, dim, nlist)
        train = rng.choice(n, min(n, 64 * nlist), replace=False)
        index.train(_embed(ro[train].astype(np.float64), rr[train].astype(np.float64), h[train], scale))
        max_rr = max_c = 0.0
        for s in range(0, n, 500_000):
            e = slice(s, min(n, s + 500_000))
            ro_e, rr_e, c_e = ro[e].astype(np.float64), rr[e].astype(np.float64), c[e].astype(np.float64)
            index.add(_embed(ro_e, rr_e, h[e], scale))
            max_rr = max(max_rr, float(np.linalg.norm(rr_e, axis=1).max()))
            max_c = max(max_c, float(np.linalg.norm(c_e.reshape(len(c_e), -1), axis=1).max()))
        index.nprobe = min(self.nprobe, nlist)
        return ApproxPrepared(tuple(sensors), index, ro.astype(np.float32, copy=False),
                              rr.astype(np.float32, copy=False), c.astype(np.float32, copy=False), scale, max_rr, max_c)

    def candidates(self, prepared: ApproxPrepared, features: Features) -> NDArray[np.int64]:
        """Candidate rows ``(n_q, n_candidates)`` (``-1`` where the index found fewer)."""
        self._check()
        f = features
        ro_q = f.relative_orientations()
        rr_q = f.ranges if f.ranges is not None else np.zeros((f.n_frames, prepared.rr.shape[1]))
        h_q = f.heights if f.heights is not None else np.zeros((f.n_frames, prepared.c.shape[1]))
        _d, idx = prepared.index.search(_embed(ro_q, rr_q, h_q, prepared.scale),
                                        min(self.n_candidates, prepared.n_rows))
        return idx.astype(np.int64)

    def neighbours(self, prepared: ApproxPrepared, features: Features, k: int,
                   gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Rows ``(n_q, k)`` nearest first and their re-ranked distances (eq. 5.29 with the bound, less the
        constant ``Σ γ log S``)."""
        cand = self.candidates(prepared, features)
        valid = cand >= 0
        cs = np.where(valid, cand, 0)
        f = features
        d = np.zeros(cand.shape)
        g = {x: float(gamma.get(x, 0.0)) for x in ("ro", "rr", "rh")}
        with np.errstate(divide="ignore"):
            if g["ro"] > 0:
                q = f.relative_orientations()[:, None]  # (n_q, 1, B-1, 4)
                p = prepared.ro[cs].astype(np.float64)
                chord = np.minimum(np.linalg.norm(p - q, axis=-1), np.linalg.norm(p + q, axis=-1))
                d_ro = (4.0 * np.arcsin(np.minimum(chord / 2.0, 1.0))).mean(axis=-1)  # 2 arccos|q·p|, eq. 5.23
                d -= g["ro"] * np.log(np.pi - d_ro)
            if g["rr"] > 0:
                r = f.ranges
                d_rr = np.linalg.norm(prepared.rr[cs] - r[:, None], axis=-1)
                d -= g["rr"] * np.log(np.linalg.norm(r, axis=1)[:, None] + prepared.max_rr - d_rr)
            if g["rh"] > 0:
                z = rot.to_matrix(f.reference)[:, 2, :]
                hb = np.einsum("qd,qcjd->qcj", z, prepared.c[cs].astype(np.float64))
                d_rh = np.linalg.norm(hb - f.heights[:, None], axis=-1)
                d -= g["rh"] * np.log(np.linalg.norm(f.heights, axis=1)[:, None] + prepared.max_c - d_rh)
        d[~valid] = np.inf
        kk = min(k, cand.shape[1])
        order = np.lexsort((cand, d), axis=-1)[:, :kk]  # nearest first, ties to the lower row
        rows = np.take_along_axis(cand, order, axis=1)
        return rows, np.take_along_axis(d, order, axis=1)

    def query(self, prepared: ApproxPrepared, features: Features, k: int,
              gamma: Mapping[str, float]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        rows, d = self.neighbours(prepared, features, k, gamma)
        return rows, weights_over_k(d)
