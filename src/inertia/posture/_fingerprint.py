"""Fingerprinting localisation (thesis ch. 2.3.1): the radio map, deterministic kNN and probabilistic p-kNN.

- Radio map: one fingerprint per trained position, the arithmetic mean of that position's fingerprint vectors
  (``radio_map="mean"``, the thesis's); ``radio_map="rows"`` keeps every training vector as its own fingerprint
  (the usual WiFi baseline, e.g. UJIIndoorLoc's published 1-NN).
- :class:`KNNFingerprint`: the ``k`` fingerprints closest to the online vector (Euclidean, Manhattan, or the
  Sørensen/Bray-Curtis distance often best on WiFi RSS) interpolated with Shepard weights
  ``w_i = 1 / (d_i^p_s + 0.0001)`` (eqs. 2.1-2.2).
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

__all__ = ["METRICS", "KNNFingerprint", "ProbabilisticKNN", "group_positions", "shepard_weights"]

METRICS = {"euclidean": "euclidean", "manhattan": "cityblock", "sorensen": "braycurtis"}
"""Our distance names -> scipy's ``cdist`` names."""

_CHUNK = 256


def shepard_weights(d: ArrayLike, p_s: float) -> NDArray[np.float64]:
    """Shepard interpolation weights ``1 / (d^p_s + 0.0001)`` (eq. 2.2), any shape, normalised along the last axis
    (eq. 2.1's ``w_i / Σ w_j``)."""
    w = 1.0 / (np.asarray(d, dtype=np.float64) ** p_s + 1e-4)
    return w / w.sum(axis=-1, keepdims=True)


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

    Attributes
    ----------
    fingerprints_ : ``(L, n_used_anchors)`` radio map (dBm). positions_ : ``(L, n_dims)`` fingerprint positions (m).
    columns_ : used columns of ``X``. n_features_in_ : columns of ``X`` at fit.
    """

    def __init__(self, k: int = 3, p_s: float = 1.0, metric: str = "euclidean", anchors: list[int] | None = None,
                 radio_map: str = "mean", missing_dbm: float = -100.0) -> None:
        self.k = k
        self.p_s = p_s
        self.metric = metric
        self.anchors = anchors
        self.radio_map = radio_map
        self.missing_dbm = missing_dbm

    def fit(self, X: ArrayLike, y: ArrayLike, groups: ArrayLike | None = None) -> KNNFingerprint:
        """Build the radio map from training fingerprint vectors ``X`` (dBm) at positions ``y`` (m).

        ``groups`` (optional, one label per row) names each row's trained position; default: its distinct ``y``.
        """
        self._check_common()
        if self.metric not in METRICS:
            raise ValidationError(f"metric must be one of {sorted(METRICS)}, got {self.metric!r}")
        if not (np.isfinite(self.p_s) and self.p_s > 0):
            raise ValidationError(f"p_s must be > 0, got {self.p_s!r}")
        if self.radio_map not in ("mean", "rows"):
            raise ValidationError(f"radio_map must be 'mean' or 'rows', got {self.radio_map!r}")
        Xa, ya = self._prep(X, y, reset=True)
        self.columns_ = self._columns(Xa.shape[1])
        self.y_1d_ = ya.ndim == 1
        y2 = ya.reshape(len(ya), -1).astype(np.float64)
        if self.radio_map == "rows":
            self.fingerprints_, self.positions_ = Xa[:, self.columns_].copy(), y2.copy()
        else:
            inv, n = group_positions(y2, groups)
            self.fingerprints_ = _mean_by(Xa[:, self.columns_], inv, n)
            self.positions_ = _mean_by(y2, inv, n)
        return self

    def kneighbors(self, X: ArrayLike, n_neighbors: int | None = None) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Distances ``(n, k)`` and radio-map indices ``(n, k)`` of the ``n_neighbors`` closest fingerprints,
        nearest first (ties: lower index first)."""
        check_is_fitted(self, "fingerprints_")
        Xa = self._prep(X)
        k = min(int(n_neighbors or self.k), len(self.fingerprints_))
        dist = np.empty((len(Xa), k))
        idx = np.empty((len(Xa), k), dtype=np.intp)
        for s in range(0, len(Xa), _CHUNK):
            d = cdist(Xa[s:s + _CHUNK], self.fingerprints_, METRICS[self.metric])
            d = np.nan_to_num(d, nan=0.0)  # Bray-Curtis of two all-zero vectors: identical
            part = np.argpartition(d, k - 1, axis=1)[:, :k] if k < d.shape[1] else np.tile(np.arange(k), (len(d), 1))
            pd = np.take_along_axis(d, part, axis=1)
            order = np.lexsort((part, pd), axis=1)
            idx[s:s + _CHUNK] = np.take_along_axis(part, order, axis=1)
            dist[s:s + _CHUNK] = np.take_along_axis(pd, order, axis=1)
        return dist, idx

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """Positions (m), ``(n,)`` or ``(n, n_dims)`` as ``y`` at fit (eq. 2.1)."""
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
