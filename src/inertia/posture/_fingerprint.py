"""Fingerprinting localisation (thesis ch. 2.3.1): the radio map, deterministic kNN and probabilistic p-kNN.

- Radio map: one fingerprint per trained position, the arithmetic mean of that position's fingerprint vectors
  (``radio_map="mean"``, the thesis's); ``radio_map="rows"`` keeps every training vector as its own fingerprint
  (the usual WiFi baseline, e.g. UJIIndoorLoc's published 1-NN).
- :class:`KNNFingerprint`: the ``k`` fingerprints closest to the online vector (Euclidean, Manhattan, or the
  Sørensen/Bray-Curtis distance often best on WiFi RSS) interpolated with Shepard weights
  ``w_i = 1 / (d_i^p_s + 0.0001)`` (eqs. 2.1-2.2). ``zone_first=True`` makes it hierarchical (a common WiFi
  practice, e.g. building and floor first): the zone is the Shepard-weighted vote of the k nearest fingerprints,
  and the position is interpolated from the k nearest fingerprints *of that zone*.
- :class:`ProbabilisticKNN`: per trained position and anchor, the RSS PMF by the histogram method (bin width
  ``bin_db``, a floor ``pmf_floor`` for values never seen at that position, so that one unseen value does not
  zero a posterior); Bayes posteriors with uniform priors ``1/L`` (eq. 2.4); the ``k`` positions of largest
  posterior interpolated with posterior weights (eq. 2.3).

Both take ``X`` as ``(n, n_anchors)`` RSS in dBm (NaN: not heard / packet lost, replaced by ``missing_dbm``) and
``y`` as ``(n,)`` or ``(n, n_dims)`` positions (m); ``anchors`` selects a subset of the columns. Rows are
independent samples, so both run scikit-learn's check suite.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.distance import cdist
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted, validate_data

from inertia.core.errors import ValidationError

__all__ = ["METRICS", "KNNFingerprint", "ProbabilisticKNN", "group_positions", "shepard_weights", "sorted_neighbours",
           "vote"]

METRICS = {"euclidean": "euclidean", "manhattan": "cityblock", "sorensen": "braycurtis"}
"""Our distance names -> scipy's ``cdist`` names."""

_CHUNK = 256


def shepard_weights(d: ArrayLike, p_s: float) -> NDArray[np.float64]:
    """Shepard interpolation weights ``1 / (d^p_s + 0.0001)`` (eq. 2.2), any shape, normalised along the last axis
    (eq. 2.1's ``w_i / Σ w_j``)."""
    w = 1.0 / (np.asarray(d, dtype=np.float64) ** p_s + 1e-4)
    return w / w.sum(axis=-1, keepdims=True)


def sorted_neighbours(D: NDArray[np.float64], k: int) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """The ``k`` smallest entries of each row of ``D``, nearest first (ties: lower index first), and their
    columns; ``inf`` entries are never chosen before finite ones."""
    k = min(k, D.shape[1])
    part = np.argpartition(D, k - 1, axis=1)[:, :k] if k < D.shape[1] else np.tile(np.arange(k), (len(D), 1))
    pd = np.take_along_axis(D, part, axis=1)
    order = np.lexsort((part, pd), axis=1)
    return np.take_along_axis(pd, order, axis=1), np.take_along_axis(part, order, axis=1)


def vote(labels: NDArray[np.int64], idx: NDArray[np.intp], w: NDArray[np.float64]) -> NDArray[np.int64]:
    """Weighted majority of the neighbours' ``labels`` (ties: the nearest neighbour's label)."""
    lab = labels[idx]
    score = np.stack([(w * (lab == lab[:, [j]])).sum(axis=1) for j in range(lab.shape[1])], axis=1)
    return lab[np.arange(len(lab)), np.argmax(score, axis=1)]


def group_positions(y: NDArray[np.float64], groups: ArrayLike | None) -> tuple[NDArray[np.intp], int]:
    """Index of each training row's trained position: its ``groups`` label, or its distinct ``y`` row."""
    if groups is None:
        _, inv = np.unique(y.reshape(len(y), -1), axis=0, return_inverse=True)
    else:
        g = np.asarray(groups)
        if g.shape[:1] != y.shape[:1]:
            raise ValidationError(f"groups has {g.shape[:1]} rows, expected one per row of X ({len(y)})")
        _, inv = np.unique(g, axis=0, return_inverse=True) if g.ndim > 1 else np.unique(g, return_inverse=True)
    inv = np.asarray(inv).ravel()
    return inv, int(inv.max()) + 1


def _mean_by(values: NDArray[np.float64], inv: NDArray[np.intp], n: int) -> NDArray[np.float64]:
    out = np.zeros((n, values.shape[1]))
    np.add.at(out, inv, values)
    return out / np.bincount(inv, minlength=n)[:, None]


class _FingerprintBase(RegressorMixin, BaseEstimator):
    """Shared validation: parameters, anchor subset, NaN -> ``missing_dbm``, positions 1-D or 2-D."""

    def _check_common(self) -> None:
        if not isinstance(self.k, int | np.integer) or isinstance(self.k, bool) or self.k < 1:
            raise ValidationError(f"k must be an integer >= 1, got {self.k!r}")
        if not np.isfinite(self.missing_dbm):
            raise ValidationError(f"missing_dbm must be a finite RSS in dBm, got {self.missing_dbm!r}")

    def _columns(self, n_features: int) -> NDArray[np.intp]:
        if self.anchors is None:
            return np.arange(n_features)
        cols = np.asarray(self.anchors)
        if cols.ndim != 1 or cols.size == 0 or not np.issubdtype(cols.dtype, np.integer):
            raise ValidationError(f"anchors must be a non-empty list of column indices, got {self.anchors!r}")
        if cols.min() < 0 or cols.max() >= n_features:
            raise ValidationError(f"anchors {self.anchors!r} out of range for {n_features} anchor columns")
        return cols

    def _prep(self, X: ArrayLike, y: ArrayLike | None = None, reset: bool = False) -> Any:
        if not reset:
            Xa = validate_data(self, X, reset=reset, ensure_all_finite="allow-nan", dtype=np.float64)
            return np.where(np.isnan(Xa), self.missing_dbm, Xa)[:, self.columns_]
        Xa, ya = validate_data(self, X, y, reset=reset, ensure_all_finite="allow-nan", dtype=np.float64,
                               multi_output=True, y_numeric=True)
        return np.where(np.isnan(Xa), self.missing_dbm, Xa), ya

    def _interpolate(self, idx: NDArray[np.intp], w: NDArray[np.float64]) -> NDArray[np.float64]:
        pos = np.einsum("qk,qkd->qd", w, self.positions_[idx])
        return pos[:, 0] if self.y_1d_ else pos

    def __sklearn_tags__(self) -> Any:
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        tags.target_tags.multi_output = True
        return tags


class KNNFingerprint(_FingerprintBase):
    """Deterministic fingerprinting: kNN with Shepard weights (thesis eqs. 2.1-2.2).

    Parameters
    ----------
    k : int
        Neighbours (fingerprints) interpolated; ``k=1`` is the nearest neighbour (``p_s`` has no effect).
    p_s : float
        Shepard exponent (> 0; the thesis uses integers 1-6).
    metric : {"euclidean", "manhattan", "sorensen"}
        Distance in the space of RSS vectors (dB, or the representation ``X`` is in).
    anchors : list of int or None
        Columns of ``X`` used (an anchor subset); None: all.
    radio_map : {"mean", "rows"}
        ``"mean"``: one fingerprint per trained position (mean vector); ``"rows"``: every training row.
    missing_dbm : float
        RSS that stands for "not heard" (NaN in ``X``), dBm.
    zone_first : bool
        Vote the zone (``zones`` at fit) among the k nearest first, then interpolate within that zone.

    Attributes
    ----------
    fingerprints_ : ``(L, n_used_anchors)`` radio map (dBm). positions_ : ``(L, n_dims)`` fingerprint positions (m).
    zones_ : ``(L,)`` integer zone of each fingerprint (``zones`` at fit; all 0 without).
    columns_ : used columns of ``X``. n_features_in_ : columns of ``X`` at fit.
    """

    def __init__(self, k: int = 3, p_s: float = 1.0, metric: str = "euclidean", anchors: list[int] | None = None,
                 radio_map: str = "mean", missing_dbm: float = -100.0, zone_first: bool = False) -> None:
        self.k = k
        self.p_s = p_s
        self.metric = metric
        self.anchors = anchors
        self.radio_map = radio_map
        self.missing_dbm = missing_dbm
        self.zone_first = zone_first

    def fit(self, X: ArrayLike, y: ArrayLike, groups: ArrayLike | None = None,
            zones: ArrayLike | None = None) -> KNNFingerprint:
        """Build the radio map from training fingerprint vectors ``X`` (dBm) at positions ``y`` (m).

        ``groups`` (optional, one label per row) names each row's trained position; default: its distinct ``y``.
        ``zones`` (optional, one integer per row, e.g. ``building * 10 + floor``): needed by ``zone_first``; with
        ``radio_map="mean"`` a trained position takes the zone of its first row.
        """
        self._check_common()
        if self.metric not in METRICS:
            raise ValidationError(f"metric must be one of {sorted(METRICS)}, got {self.metric!r}")
        if not (np.isfinite(self.p_s) and self.p_s > 0):
            raise ValidationError(f"p_s must be > 0, got {self.p_s!r}")
        if self.radio_map not in ("mean", "rows"):
            raise ValidationError(f"radio_map must be 'mean' or 'rows', got {self.radio_map!r}")
        if self.zone_first not in (True, False):
            raise ValidationError(f"zone_first must be True or False, got {self.zone_first!r}")
        if self.zone_first and zones is None:
            raise ValidationError("zone_first=True needs zones at fit (one integer zone per training row)")
        Xa, ya = self._prep(X, y, reset=True)
        self.columns_ = self._columns(Xa.shape[1])
        self.y_1d_ = ya.ndim == 1
        y2 = ya.reshape(len(ya), -1).astype(np.float64)
        z = np.zeros(len(Xa), dtype=np.int64) if zones is None else np.asarray(zones).reshape(-1)
        if z.shape != (len(Xa),) or not np.issubdtype(z.dtype, np.integer):
            raise ValidationError(f"zones must be one integer per row of X ({len(Xa)}), got shape {z.shape}")
        if self.radio_map == "rows":
            self.fingerprints_, self.positions_ = Xa[:, self.columns_].copy(), y2.copy()
            self.zones_ = z.astype(np.int64)
        else:
            inv, n = group_positions(y2, groups)
            self.fingerprints_ = _mean_by(Xa[:, self.columns_], inv, n)
            self.positions_ = _mean_by(y2, inv, n)
            first = np.full(n, -1, dtype=np.intp)
            first[inv[::-1]] = np.arange(len(inv))[::-1]
            self.zones_ = z[first].astype(np.int64)
        return self

    def _distances(self, Xa: NDArray[np.float64]) -> NDArray[np.float64]:
        d = cdist(Xa, self.fingerprints_, METRICS[self.metric])
        return np.nan_to_num(d, nan=0.0)  # Bray-Curtis of two all-zero vectors: identical

    def kneighbors(self, X: ArrayLike, n_neighbors: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Distances ``(n, k)`` and radio-map indices ``(n, k)`` of the ``n_neighbors`` closest fingerprints,
        nearest first (ties: lower index first)."""
        check_is_fitted(self, "fingerprints_")
        Xa = self._prep(X)
        k = min(int(n_neighbors or self.k), len(self.fingerprints_))
        dist = np.empty((len(Xa), k))
        idx = np.empty((len(Xa), k), dtype=np.intp)
        for s in range(0, len(Xa), _CHUNK):
            dist[s:s + _CHUNK], idx[s:s + _CHUNK] = sorted_neighbours(self._distances(Xa[s:s + _CHUNK]), k)
        return dist, idx

    def _zone_neighbours(self, X: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.intp]]:
        """Voted zone ``(n,)`` and the distances / indices ``(n, k)`` of the neighbours the position uses."""
        check_is_fitted(self, "fingerprints_")
        Xa = self._prep(X)
        k = min(int(self.k), len(self.fingerprints_))
        zone = np.empty(len(Xa), dtype=np.int64)
        dist, idx = np.empty((len(Xa), k)), np.empty((len(Xa), k), dtype=np.intp)
        for s in range(0, len(Xa), _CHUNK):
            D = self._distances(Xa[s:s + _CHUNK])
            d, i = sorted_neighbours(D, k)
            z = vote(self.zones_, i, shepard_weights(d, self.p_s))
            if self.zone_first:
                d, i = sorted_neighbours(np.where(self.zones_[None, :] == z[:, None], D, np.inf), k)
                i = np.where(np.isfinite(d), i, i[:, :1])  # a zone smaller than k: repeat its nearest
                d = np.where(np.isfinite(d), d, d[:, :1])
            zone[s:s + _CHUNK], dist[s:s + _CHUNK], idx[s:s + _CHUNK] = z, d, i
        return zone, dist, idx

    def predict_zone(self, X: ArrayLike) -> NDArray[np.int64]:
        """``(n,)`` zone of each row: the Shepard-weighted vote of its k nearest fingerprints' ``zones_``."""
        return self._zone_neighbours(X)[0]

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """Positions (m), ``(n,)`` or ``(n, n_dims)`` as ``y`` at fit (eq. 2.1)."""
        if self.zone_first:
            _, dist, idx = self._zone_neighbours(X)
        else:
            dist, idx = self.kneighbors(X)
        return self._interpolate(idx, shepard_weights(dist, self.p_s))


class ProbabilisticKNN(_FingerprintBase):
    """Probabilistic fingerprinting p-kNN: histogram PMFs, Bayes posteriors, uniform priors (eqs. 2.3-2.4).

    Parameters
    ----------
    k : int
        Positions of largest posterior interpolated (eq. 2.3).
    bin_db : float
        Histogram bin width (dB; 802.15.4 radios report integer dBm, so 1 dB is their resolution).
    pmf_floor : float
        Probability given to an RSS never seen at a position (then the PMF is renormalised), in (0, 1).
    anchors, missing_dbm : as :class:`KNNFingerprint`.

    Attributes
    ----------
    log_pmf_ : ``(n_used_anchors, n_bins, L)`` float32 log PMFs. bin_lo_ : lower edge of the first bin (dBm).
    positions_ : ``(L, n_dims)`` trained positions (m).
    """

    def __init__(self, k: int = 3, bin_db: float = 1.0, pmf_floor: float = 1e-3, anchors: list[int] | None = None,
                 missing_dbm: float = -100.0) -> None:
        self.k = k
        self.bin_db = bin_db
        self.pmf_floor = pmf_floor
        self.anchors = anchors
        self.missing_dbm = missing_dbm

    def fit(self, X: ArrayLike, y: ArrayLike, groups: ArrayLike | None = None) -> ProbabilisticKNN:
        """Histogram PMFs per trained position and anchor from training vectors ``X`` (dBm) at ``y`` (m)."""
        self._check_common()
        if not (np.isfinite(self.bin_db) and self.bin_db > 0):
            raise ValidationError(f"bin_db must be > 0 dB, got {self.bin_db!r}")
        if not (0 < self.pmf_floor < 1):
            raise ValidationError(f"pmf_floor must be in (0, 1), got {self.pmf_floor!r}")
        Xa, ya = self._prep(X, y, reset=True)
        self.columns_ = self._columns(Xa.shape[1])
        self.y_1d_ = ya.ndim == 1
        y2 = ya.reshape(len(ya), -1).astype(np.float64)
        inv, n = group_positions(y2, groups)
        self.positions_ = _mean_by(y2, inv, n)
        Xu = Xa[:, self.columns_]
        self.bin_lo_ = float(Xu.min()) - 0.5 * self.bin_db
        self.n_bins_ = int((Xu.max() - self.bin_lo_) // self.bin_db) + 1
        b = self._bins(Xu)
        counts = np.zeros((Xu.shape[1], self.n_bins_, n))
        for a in range(Xu.shape[1]):
            np.add.at(counts[a], (b[:, a], inv), 1.0)
        pmf = np.maximum(counts / np.bincount(inv, minlength=n)[None, None, :], self.pmf_floor)
        pmf /= pmf.sum(axis=1, keepdims=True)
        self.log_pmf_ = np.log(pmf).astype(np.float32)
        self.log_floor_ = float(np.log(self.pmf_floor))
        return self

    def _bins(self, Xu: NDArray[np.float64]) -> NDArray[np.intp]:
        return np.floor((Xu - self.bin_lo_) / self.bin_db).astype(np.intp)

    def log_likelihood(self, X: ArrayLike) -> NDArray[np.float64]:
        """``(n, L)`` log P(r | s_l) (independent anchors; an RSS outside the trained range gets the floor)."""
        check_is_fitted(self, "log_pmf_")
        b = self._bins(self._prep(X))
        out = np.zeros((len(b), len(self.positions_)))
        inside = (b >= 0) & (b < self.n_bins_)
        bc = np.clip(b, 0, self.n_bins_ - 1)
        for a in range(b.shape[1]):
            out += np.where(inside[:, a, None], self.log_pmf_[a, bc[:, a], :], self.log_floor_)
        return out

    def predict_posterior(self, X: ArrayLike) -> NDArray[np.float64]:
        """``(n, L)`` posteriors P(s_l | r) with uniform priors (eq. 2.4)."""
        ll = self.log_likelihood(X)
        p = np.exp(ll - ll.max(axis=1, keepdims=True))
        return p / p.sum(axis=1, keepdims=True)

    def kneighbors(self, X: ArrayLike, n_neighbors: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Posteriors ``(n, k)`` and indices ``(n, k)`` of the ``n_neighbors`` most probable positions, largest
        first."""
        post = self.predict_posterior(X)
        k = min(int(n_neighbors or self.k), post.shape[1])
        idx = np.argsort(-post, axis=1, kind="stable")[:, :k]
        return np.take_along_axis(post, idx, axis=1), idx

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """Positions (m), posterior-weighted over the ``k`` most probable trained positions (eq. 2.3)."""
        p, idx = self.kneighbors(X)
        return self._interpolate(idx, p / p.sum(axis=1, keepdims=True))
