"""The trained threshold classifier of thesis ch. 3.2.2: offline training and the online phase.

Online phase, per activity ``a``: coarse classification (every feature of ``C_a*`` between its thresholds
``t1*(a, f)`` and ``t2*(a, f)``), refinement with ``l1*, l2*, l3*`` (:mod:`inertia.activity._refine`), then the
priority-based combination (the detected activity of highest priority ``q*(a)`` wins; none detected is null).

Training, exactly as ch. 3.2.2 ('Algorithm Training', figs. 3.2-3.4):

1. For every separation ``s = (S_T / S_O)`` of the training data, activity ``a``, feature ``f`` and ``r`` in ``R``:
   the thresholds are the ends of the shortest interval holding ``r %`` of the PMF of ``f``'s samples of ``a``
   in ``S_T`` (a run of consecutive bins: cumulative counts and one ``searchsorted``; with bin width 0, the
   samples themselves, one ``argmin`` over ``v[i + k - 1] - v[i]``).
2. For every combination ``G_a = (C_a, r_p, r_dev)`` the AND of the detections on ``S_O`` is scored by its F1;
   ``G_a*`` maximises the mean F1 over separations. All ``2^F - 1`` subsets are scored at once: each sample's
   pass/fail pattern over the features is a bit mask, and the true/false positives of every subset ``C`` are the
   counts of samples whose mask contains ``C`` (a superset-sum over the mask histogram, ``O(F 2^F)``).
3. Refinement: ``(l1*, l2*, l3*)`` maximise the mean F1 over separations of the refined ``G_a*`` detections, by
   grid search over run lengths and cumulative counts (:func:`~inertia.activity._refine.refine_grid_counts`).
4. Priorities: for each metric ``m`` (f1, precision, recall, specificity, accuracy) ``q_m(a)`` is ``a``'s mean
   metric over separations; ``q*`` is the ``q_m`` whose combination has the best mean weighted F1.
5. The thresholds of ``G_a*`` are estimated again on the whole training set.

Separations (the thesis does not say how it separated its data): every labelled episode (run of one label) is cut
into ``S`` consecutive parts; separation ``s`` holds out part ``s`` of every episode (``S_O``, kept in time order)
and estimates the thresholds on the rest. Null (unlabelled/transition) samples are in the sequences but score as
neither positive nor negative (the thesis leaves 'undefined' samples out of its metric). Ties are broken towards
fewer features, then lower ``r``, then shorter refinement lengths.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from inertia.activity._refine import refine, refine_grid_counts
from inertia.core.errors import ValidationError

__all__ = ["L1_GRID_S", "L23_GRID_S", "METRICS", "R_GRID", "OnlineThreshold", "ThresholdClassifier"]

R_GRID = tuple(range(90, 101))
"""The thesis's ``R`` (percent of probability mass)."""
L1_GRID_S = tuple(i / 30 for i in range(61))
"""The thesis's ``L1 = 0..60`` samples at OPPORTUNITY's 30 Hz, in seconds."""
L23_GRID_S = tuple(i / 30 for i in range(0, 201, 5))
"""The thesis's ``L2 = L3 = 0, 5, ..., 200`` samples at 30 Hz, in seconds."""
BIN_WIDTH_P = 0.05
"""PMF bin width of p-features (dimensionless): thresholds are bin edges (the thesis's PMFs, figs. 3.5-3.6)."""
BIN_WIDTH_DEV = 0.1
"""PMF bin width of dev-features (m/s^2, about 0.01 g)."""
METRICS = ("f1", "precision", "recall", "specificity", "accuracy")
MAX_FEATURES = 16


def _grid_samples(grid_s: Sequence[float], rate: float, name: str) -> NDArray[np.int64]:
    g = np.asarray(grid_s, dtype=np.float64)
    if g.ndim != 1 or g.size == 0 or not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ValidationError(f"{name} must be a non-empty list of lengths >= 0 s")
    return np.unique(np.round(g * rate).astype(np.int64))


def _shortest(v: NDArray[np.float64], r: NDArray[np.float64], width: float
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Ends of the shortest interval holding at least ``r`` % of the sorted values ``v`` (NaN if ``v`` is empty).

    ``width > 0``: the interval is a run of consecutive PMF bins ``[k w, (k + 1) w)`` and its ends are bin edges;
    ``width == 0``: its ends are samples.
    """
    n = v.size
    t1 = np.full(r.size, np.nan)
    t2 = np.full(r.size, np.nan)
    if n == 0:
        return t1, t2
    if width > 0:
        b = np.floor(v / width).astype(np.int64)
        b0 = int(b[0])
        counts = np.bincount(b - b0)
        cum = np.concatenate([[0], np.cumsum(counts)])
    for j, rr in enumerate(r):
        k = min(n, max(1, int(np.ceil(rr / 100.0 * n - 1e-9))))
        if width > 0:
            # for each first bin i, the last bin e with cum[e + 1] - cum[i] >= k
            e = np.searchsorted(cum, cum[:-1] + k, side="left") - 1
            okb = e < counts.size
            span = np.where(okb, e - np.arange(counts.size), np.iinfo(np.int64).max)
            i = int(np.argmin(span))
            t1[j], t2[j] = (b0 + i) * width, (b0 + e[i] + 1) * width
        else:
            w = v[k - 1:] - v[: n - k + 1]
            i = int(np.argmin(w))
            t1[j], t2[j] = v[i], v[i + k - 1]
    return t1, t2


def _thresholds(X: NDArray[np.float64], codes: NDArray[np.int64], n_classes: int, r: NDArray[np.float64],
                widths: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(A, R, F)`` lower and upper thresholds."""
    F = X.shape[1]
    t1 = np.full((n_classes, r.size, F), np.nan)
    t2 = np.full_like(t1, np.nan)
    for a in range(n_classes):
        Xa = X[codes == a]
        for f in range(F):
            v = Xa[:, f]
            t1[a, :, f], t2[a, :, f] = _shortest(np.sort(v[np.isfinite(v)]), r, float(widths[f]))
    return t1, t2


def _superset_sums(h: NDArray[np.float64], F: int) -> NDArray[np.float64]:
    """For every subset mask ``C``, the sum of ``h[m]`` over masks ``m`` containing ``C`` (last axis ``2^F``)."""
    h = h.copy()
    lead = h.shape[:-1]
    for b in range(F):
        v = h.reshape((*lead, 2 ** (F - b - 1), 2, 2 ** b))
        v[..., 0, :] += v[..., 1, :]
    return h


def _f1(tp: NDArray[np.float64], fp: NDArray[np.float64], p: float) -> NDArray[np.float64]:
    den = tp + fp + p
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, 2 * tp / den, 0.0)


def _metric(m: str, tp: float, fp: float, p: float, n: float) -> float:
    fn, tn = p - tp, n - fp
    if m == "f1":
        return 2 * tp / (2 * tp + fp + fn) if tp + fp + fn > 0 else 0.0
    if m == "precision":
        return tp / (tp + fp) if tp + fp > 0 else 0.0
    if m == "recall":
        return tp / p if p > 0 else 0.0
    if m == "specificity":
        return tn / n if n > 0 else 0.0
    if m == "accuracy":
        return (tp + tn) / (p + n) if p + n > 0 else 0.0
    raise ValidationError(f"metric must be one of {', '.join(METRICS)}, got {m!r}")


def weighted_f1_codes(true: NDArray[np.int64], pred: NDArray[np.int64], n_classes: int) -> float:
    """Weighted F1 over labelled samples (``true >= 0``) of integer codes (``-1`` = null)."""
    lab = true >= 0
    t, p = true[lab], pred[lab]
    if t.size == 0:
        return 0.0
    total = 0.0
    for a in range(n_classes):
        ta, pa = t == a, p == a
        tp = float(np.sum(ta & pa))
        den = float(ta.sum() + pa.sum())
        total += (ta.sum() / t.size) * (2 * tp / den if den else 0.0)
    return float(total)


def _separations(codes: NDArray[np.int64], S: int) -> NDArray[np.int64]:
    """Part index (0..S-1) of every sample: each run of one label cut into ``S`` consecutive parts."""
    n = codes.size
    change = np.flatnonzero(codes[1:] != codes[:-1]) + 1
    starts = np.concatenate([[0], change])
    lens = np.diff(np.concatenate([starts, [n]]))
    pos = np.arange(n) - np.repeat(starts, lens)
    return np.minimum((pos * S) // np.repeat(lens, lens), S - 1).astype(np.int64)


def _combine(dets: NDArray[np.bool_], priority: NDArray[np.float64]) -> NDArray[np.int64]:
    """``(A, n)`` detections -> ``(n,)`` codes; the highest priority wins (ties: the lower code), none: -1."""
    out = np.full(dets.shape[1], -1, dtype=np.int64)
    for a in sorted(range(dets.shape[0]), key=lambda k: (priority[k], -k)):
        out[dets[a]] = a
    return out


def _coarse(X: NDArray[np.float64], feats: Sequence[int], t1: NDArray[np.float64], t2: NDArray[np.float64],
            is_p: NDArray[np.bool_], rp: int, rd: int) -> NDArray[np.bool_]:
    """Coarse detections: every feature of ``feats`` inside its thresholds (``(R, F)``, rows ``rp``/``rd``)."""
    w = np.ones(X.shape[0], dtype=bool)
    for f in feats:
        ri = rp if is_p[f] else rd
        with np.errstate(invalid="ignore"):
            w &= (X[:, f] >= t1[ri, f]) & (X[:, f] <= t2[ri, f])
    return w


class ThresholdClassifier(ClassifierMixin, BaseEstimator):
    """The low-complexity activity classifier of thesis ch. 3 (a scikit-learn estimator on per-sample features).

    Rows of ``X`` are consecutive samples of a continuous recording (time first): the refinement step looks at
    run lengths, so this is a time-series learner (shuffling rows changes its output).

    Parameters
    ----------
    rate_hz
        Sampling rate of the rows (Hz): the refinement grids are in seconds and become samples at this rate.
    feature_kinds
        ``"p"`` or ``"dev"`` per column (which ``r`` applies: ``r_p`` or ``r_dev``); None: every column ``"p"``.
    r_grid
        ``R``: percentages of probability mass (thesis: 90..100).
    l1_grid_s, l2_grid_s, l3_grid_s
        ``L1``, ``L2``, ``L3`` in seconds (thesis: 0..60, 0..200 step 5 samples at 30 Hz).
    n_separations
        ``S``, the number of separations of the training data (thesis: 3).
    metrics
        ``M``, the candidate priority metrics.
    allowed_features
        Column indices ``C_a`` may use (a node/feature configuration); None: all.
    null_label
        The label of unlabelled samples in ``y`` and of "nothing detected" in ``predict``.
    bin_width_p, bin_width_dev
        Bin widths of the PMFs the thresholds are read from (p: dimensionless; dev: m/s^2); 0 takes the
        thresholds from the samples themselves. The thesis reads them from PMFs (figs. 3.5-3.6) without
        stating their bins; a threshold at a bin edge also keeps a margin beyond the training samples.

    Attributes
    ----------
    classes_ : ndarray
        The activities (sorted), without the null label.
    combination_ : list of dict
        Per activity: ``features`` (column indices ``C_a*``), ``r_p``, ``r_dev``, ``mean_f1``.
    thresholds_ : ndarray
        ``(A, F, 2)``: ``t1*, t2*`` per activity and column (NaN for a column not in ``C_a*``), the columns' units.
    refinement_ : ndarray
        ``(A, 3)``: ``l1*, l2*, l3*`` in samples at ``rate_hz``.
    priority_ : ndarray
        ``(A,)``: ``q*``.
    priority_metric_ : str
        The metric whose list is ``q*``.
    training_scores_ : dict
        Mean weighted F1 over separations of each candidate priority metric.
    """

    def __init__(self, *, rate_hz: float = 30.0, feature_kinds: Sequence[str] | None = None,
                 r_grid: Sequence[float] = R_GRID, l1_grid_s: Sequence[float] = L1_GRID_S,
                 l2_grid_s: Sequence[float] = L23_GRID_S, l3_grid_s: Sequence[float] = L23_GRID_S,
                 n_separations: int = 3, metrics: Sequence[str] = METRICS,
                 allowed_features: Sequence[int] | None = None, null_label: Any = None,
                 bin_width_p: float = BIN_WIDTH_P, bin_width_dev: float = BIN_WIDTH_DEV) -> None:
        self.bin_width_p = bin_width_p
        self.bin_width_dev = bin_width_dev
        self.rate_hz = rate_hz
        self.feature_kinds = feature_kinds
        self.r_grid = r_grid
        self.l1_grid_s = l1_grid_s
        self.l2_grid_s = l2_grid_s
        self.l3_grid_s = l3_grid_s
        self.n_separations = n_separations
        self.metrics = metrics
        self.allowed_features = allowed_features
        self.null_label = null_label

    # ------------------------------------------------------------------------------------------------ checks
    def _check_params(self, F: int) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
        if not (isinstance(self.rate_hz, (int, float)) and np.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise ValidationError(f"rate_hz must be a positive number (Hz), got {self.rate_hz!r}")
        if F > MAX_FEATURES:
            raise ValidationError(f"at most {MAX_FEATURES} features (every subset is scored), got {F}")
        kinds = ["p"] * F if self.feature_kinds is None else list(self.feature_kinds)
        if len(kinds) != F or any(k not in ("p", "dev") for k in kinds):
            raise ValidationError(f"feature_kinds must name 'p' or 'dev' for each of the {F} columns, got {kinds}")
        r = np.asarray(self.r_grid, dtype=np.float64)
        if r.ndim != 1 or r.size == 0 or np.any(~np.isfinite(r)) or np.any((r <= 0) | (r > 100)):
            raise ValidationError("r_grid must be a non-empty list of percentages in (0, 100]")
        if not isinstance(self.n_separations, (int, np.integer)) or self.n_separations < 2:
            raise ValidationError(f"n_separations must be an integer >= 2, got {self.n_separations!r}")
        if not self.metrics or any(m not in METRICS for m in self.metrics):
            raise ValidationError(f"metrics must be a non-empty subset of {', '.join(METRICS)}")
        return np.array([k == "p" for k in kinds]), r

    def _allowed_mask(self, F: int) -> int:
        if self.allowed_features is None:
            return (1 << F) - 1
        idx = list(self.allowed_features)
        if not idx or any(not isinstance(i, (int, np.integer)) or not 0 <= i < F for i in idx):
            raise ValidationError(f"allowed_features must be column indices in 0..{F - 1}, got {idx}")
        return sum(1 << int(i) for i in set(idx))

    def _codes(self, y: ArrayLike) -> tuple[NDArray[Any], NDArray[np.int64]]:
        ya = np.asarray(y, dtype=object)
        null = np.array([v is None or v == self.null_label or (isinstance(v, float) and np.isnan(v))
                         for v in ya], dtype=bool) if ya.size else np.zeros(0, bool)
        classes = np.unique(np.asarray(ya[~null].tolist()))
        if classes.size < 1:
            raise ValidationError("y holds no labelled sample (every sample is null)")
        codes = np.full(ya.size, -1, dtype=np.int64)
        codes[~null] = np.searchsorted(classes, np.asarray(ya[~null].tolist()))
        return classes, codes

    # ------------------------------------------------------------------------------------------------ fit
    def fit(self, X: ArrayLike, y: ArrayLike, groups: ArrayLike | None = None) -> ThresholdClassifier:
        """Train on consecutive samples ``X`` ``(n, F)`` (SI: p-features 1, dev-features m/s^2) and labels ``y``.

        ``y`` holds an activity per sample, ``null_label`` (or None/NaN) for undefined samples. ``groups`` (e.g.
        the subject of every sample), when it has at least ``n_separations`` values, makes the separations
        whole groups (group ``k`` in part ``k mod S``, groups in sorted order): ``S_O`` is then data of subjects
        the thresholds did not see, as in a leave-subjects-out test.
        """
        return self._finish(self._prepare(X, y, groups))

    def _prepare(self, X: ArrayLike, y: ArrayLike, groups: ArrayLike | None = None) -> dict[str, Any]:
        """Steps 1-2 for every feature subset: what every configuration of the same data shares."""
        Xv, yv = validate_data(self, X, y, ensure_all_finite="allow-nan", dtype=np.float64)
        ya = np.asarray(yv, dtype=object)
        labelled = np.array([not (v is None or v == self.null_label or (isinstance(v, float) and np.isnan(v)))
                             for v in ya], dtype=bool)
        check_classification_targets(np.asarray(ya[labelled].tolist()) if labelled.any() else yv)
        n, F = Xv.shape
        is_p, r = self._check_params(F)
        rate = float(self.rate_hz)
        grids = [_grid_samples(g, rate, nm) for g, nm in ((self.l1_grid_s, "l1_grid_s"),
                                                          (self.l2_grid_s, "l2_grid_s"),
                                                          (self.l3_grid_s, "l3_grid_s"))]
        classes, codes = self._codes(yv)
        A, S, R = classes.size, int(self.n_separations), r.size
        for nm in ("bin_width_p", "bin_width_dev"):
            v = getattr(self, nm)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise ValidationError(f"{nm} must be a number >= 0, got {v!r}")
        widths = np.where(is_p, float(self.bin_width_p), float(self.bin_width_dev))
        part = _separations(codes, S)
        if groups is not None:
            g = np.asarray(groups)
            if g.shape != (n,):
                raise ValidationError(f"groups must have one value per sample ({n}), got shape {g.shape}")
            uniq, gi = np.unique(g, return_inverse=True)
            if uniq.size >= S:
                part = (gi % S).astype(np.int64)
        sel = [(np.flatnonzero(part != s), np.flatnonzero(part == s)) for s in range(S)]
        thr = [_thresholds(Xv[tr], codes[tr], A, r, widths) for tr, _ in sel]  # per s: (A, R, F) x 2
        bits = (1 << np.arange(F)).astype(np.int64)
        f1 = np.zeros((A, R, R, 1 << F))
        for s, (_, te) in enumerate(sel):
            Xo, co = Xv[te], codes[te]
            lab = co >= 0
            for a in range(A):
                t1, t2 = thr[s][0][a], thr[s][1][a]  # (R, F)
                with np.errstate(invalid="ignore"):
                    ok = (Xo[None] >= t1[:, None, :]) & (Xo[None] <= t2[:, None, :])  # (R, n_O, F)
                mp = (ok & is_p) @ bits
                md = (ok & ~is_p) @ bits
                pos = co == a
                neg = lab & ~pos
                idx = (np.arange(R)[:, None, None] * R + np.arange(R)[None, :, None]) * (1 << F) \
                    + mp[:, None, :] + md[None, :, :]
                hp = np.bincount(idx[:, :, pos].ravel(), minlength=R * R << F).reshape(R, R, 1 << F)
                hn = np.bincount(idx[:, :, neg].ravel(), minlength=R * R << F).reshape(R, R, 1 << F)
                f1[a] += _f1(_superset_sums(hp.astype(np.float64), F), _superset_sums(hn.astype(np.float64), F),
                             float(pos.sum()))
        f1 /= S
        return {"X": Xv, "codes": codes, "classes": classes, "is_p": is_p, "r": r, "grids": grids, "sel": sel,
                "thr": thr, "f1": f1, "cache": {}, "F": F, "widths": widths}

    def _finish(self, st: dict[str, Any]) -> ThresholdClassifier:
        """Steps 2 (choice within ``allowed_features``) to 5 on a prepared state."""
        Xv, codes, classes, is_p, r, sel, thr, F = (st[k] for k in ("X", "codes", "classes", "is_p", "r", "sel",
                                                                    "thr", "F"))
        L1, L2, L3 = st["grids"]
        allowed = self._allowed_mask(F)
        A, S = classes.size, len(sel)
        self.classes_ = classes
        self.n_features_in_ = F
        subsets = np.arange(1 << F)
        popcount = np.array([bin(c).count("1") for c in subsets])
        ok_sub = (subsets & ~allowed) == 0
        ok_sub[0] = False
        self.combination_ = []
        chosen = []
        for a in range(A):
            score = np.where(ok_sub[None, None, :], st["f1"][a], -np.inf)
            best = score.max()
            cand = np.argwhere(score >= best - 1e-12)
            _, rp, rd, c = min((popcount[c], rp, rd, c) for rp, rd, c in cand)
            feats = [int(f) for f in range(F) if c >> f & 1]
            chosen.append((feats, int(rp), int(rd)))
            self.combination_.append({"features": feats,
                                      "r_p": float(r[rp]) if any(is_p[f] for f in feats) else None,
                                      "r_dev": float(r[rd]) if any(not is_p[f] for f in feats) else None,
                                      "mean_f1": float(best)})
        # step 3: refinement lengths by grid search (cached per activity and combination across configurations)
        self.refinement_ = np.zeros((A, 3), dtype=np.int64)
        refined: list[list[NDArray[np.bool_]]] = [[] for _ in range(S)]
        for a in range(A):
            feats, rp, rd = chosen[a]
            key = (a, tuple(feats), rp, rd)
            if key not in st["cache"]:
                coarse = [_coarse(Xv[te], feats, thr[s][0][a], thr[s][1][a], is_p, rp, rd)
                          for s, (_, te) in enumerate(sel)]
                acc = np.zeros((L1.size, L2.size, L3.size))
                for s, (_, te) in enumerate(sel):
                    co = codes[te]
                    pos, neg = co == a, (co >= 0) & (co != a)
                    tp, fp = refine_grid_counts(coarse[s], pos, neg, L1, L2, L3)
                    acc += _f1(tp, fp, float(pos.sum()))
                i, j, k = np.unravel_index(int(np.argmax(acc)), acc.shape)  # first maximum: shortest lengths
                lens = (int(L1[i]), int(L2[j]), int(L3[k]))
                st["cache"][key] = (lens, [refine(w, *lens) for w in coarse])
            lens, ws = st["cache"][key]
            self.refinement_[a] = lens
            for s in range(S):
                refined[s].append(ws[s])
        # step 4: priorities
        z = {m: np.zeros(A) for m in self.metrics}
        for s, (_, te) in enumerate(sel):
            co = codes[te]
            lab = co >= 0
            for a in range(A):
                w = refined[s][a]
                pos, neg = co == a, lab & (co != a)
                tp, fp = float(np.sum(w & pos)), float(np.sum(w & neg))
                for m in self.metrics:
                    z[m][a] += _metric(m, tp, fp, float(pos.sum()), float(neg.sum())) / S
        self.training_scores_ = {m: float(np.mean([weighted_f1_codes(codes[te], _combine(np.array(refined[s]), z[m]),
                                                                       A) for s, (_, te) in enumerate(sel)]))
                                 for m in self.metrics}
        self.priority_metric_ = max(self.metrics, key=lambda m: (self.training_scores_[m], -list(METRICS).index(m)))
        self.priority_ = z[self.priority_metric_]
        # step 5: the thresholds of G_a* on the whole training set
        if "full" not in st:
            st["full"] = _thresholds(Xv, codes, A, r, st["widths"])
        full1, full2 = st["full"]
        self.thresholds_ = np.full((A, F, 2), np.nan)
        for a, (feats, rp, rd) in enumerate(chosen):
            for f in feats:
                ri = rp if is_p[f] else rd
                self.thresholds_[a, f] = (full1[a, ri, f], full2[a, ri, f])
        self.feature_kinds_ = ["p" if p else "dev" for p in is_p]
        return self

    def fit_configurations(self, X: ArrayLike, y: ArrayLike, configurations: Sequence[Sequence[int] | None],
                           groups: ArrayLike | None = None) -> list[ThresholdClassifier]:
        """One fitted clone per configuration (``allowed_features``), sharing the work they have in common.

        Each equals ``clone(self).set_params(allowed_features=c).fit(X, y)``; the thresholds and the subset
        scores are computed once, and refinement searches are shared between equal ``G_a*``.
        """
        from sklearn.base import clone

        st = self._prepare(X, y, groups)
        out = []
        for c in configurations:
            est = clone(self).set_params(allowed_features=None if c is None else list(c))
            est.n_features_in_ = st["F"]
            out.append(est._finish(st))
        return out

    # ------------------------------------------------------------------------------------------------ online
    def detections(self, X: ArrayLike, *, refined: bool = True) -> NDArray[np.bool_]:
        """``(A, n)`` per-activity detections (coarse, then refined unless ``refined=False``)."""
        check_is_fitted(self)
        Xv = validate_data(self, X, reset=False, ensure_all_finite="allow-nan", dtype=np.float64)
        out = np.zeros((self.classes_.size, Xv.shape[0]), dtype=bool)
        for a, comb in enumerate(self.combination_):
            w = np.ones(Xv.shape[0], dtype=bool)
            for f in comb["features"]:
                lo, hi = self.thresholds_[a, f]
                with np.errstate(invalid="ignore"):
                    w &= (Xv[:, f] >= lo) & (Xv[:, f] <= hi)
            out[a] = refine(w, *self.refinement_[a].tolist()) if refined else w
        return out

    def predict_codes(self, X: ArrayLike) -> NDArray[np.int64]:
        """``(n,)`` activity index per sample (into ``classes_``), ``-1`` where nothing is detected."""
        return _combine(self.detections(X), self.priority_)

    def predict(self, X: ArrayLike) -> NDArray[Any]:
        """``(n,)`` activity per sample; ``null_label`` where none is detected."""
        codes = self.predict_codes(X)
        classes = np.asarray(self.classes_)
        if (codes >= 0).all():
            return classes[codes]
        out = np.asarray(classes.tolist() + [self.null_label], dtype=object)[codes]
        return out

    @property
    def delay_samples_(self) -> int:
        """The online phase's bounded delay (samples): a sample's label is final this many samples later."""
        check_is_fitted(self)
        return int(self.refinement_.sum(axis=1).max()) + 1


class OnlineThreshold:
    """The online phase of a fitted :class:`ThresholdClassifier`, fed in blocks of samples (or one at a time).

    Labels come out with a bounded delay: sample ``i``'s label is emitted once sample
    ``i + delay_samples_`` has arrived (or at :meth:`finish`). It keeps ``2 * delay`` past samples; each block
    runs the batch online phase on that context plus the block, so its labels equal :meth:`predict_codes` on
    the whole stream (the refinement of a sample depends only on samples within ``l1 + l2 + l3`` of it).

    Parameters
    ----------
    model
        A fitted classifier.
    """

    def __init__(self, model: ThresholdClassifier) -> None:
        check_is_fitted(model)
        self.model = model
        self.delay = model.delay_samples_
        self._buf = np.zeros((0, model.n_features_in_))
        self._b0 = 0  # global index of the buffer's first row
        self._done = 0  # samples whose label has been emitted

    def _emit(self, upto: int) -> NDArray[np.int64]:
        if upto <= self._done:
            return np.zeros(0, dtype=np.int64)
        codes = self.model.predict_codes(self._buf)
        out = codes[self._done - self._b0: upto - self._b0]
        self._done = upto
        keep_from = max(self._b0, self._done - 2 * self.delay)
        self._buf = self._buf[keep_from - self._b0:]
        self._b0 = keep_from
        return out

    def update(self, X: ArrayLike) -> NDArray[np.int64]:
        """Add ``(k, F)`` samples; return the codes (``-1`` null) of the samples that became final, in order."""
        x = np.asarray(X, dtype=np.float64).reshape(-1, self.model.n_features_in_)
        self._buf = np.concatenate([self._buf, x])
        n_seen = self._b0 + self._buf.shape[0]
        return self._emit(n_seen - self.delay)

    def finish(self) -> NDArray[np.int64]:
        """The codes of the samples still pending (the stream has ended)."""
        return self._emit(self._b0 + self._buf.shape[0])
