"""Baselines of thesis ch. 3.3.1, scikit-learn's own estimators on sliding-window features.

kNN (k = 1, 3), nearest centroid (NCC), LDA and QDA on the centred sliding-window means of every acceleration
axis per node (m/s^2); a modern baseline, histogram gradient boosting on standard HAR window features
(mean/std/min/max of each axis and of the norm). Windows are evaluated every ``step`` samples (the window hop)
and each window's prediction holds for the samples up to the next window.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis, QuadraticDiscriminantAnalysis
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.neighbors import KNeighborsClassifier, NearestCentroid

__all__ = ["BASELINES", "baseline", "hold"]

BASELINES = ("knn1", "knn3", "ncc", "lda", "qda", "hgb")
"""Names of the baselines (``hgb`` uses the HAR features, the others the window means)."""


def baseline(name: str, seed: int = 0) -> Any:
    """A fresh scikit-learn estimator for baseline ``name``."""
    if name == "knn1":
        return KNeighborsClassifier(n_neighbors=1)
    if name == "knn3":
        return KNeighborsClassifier(n_neighbors=3)
    if name == "ncc":
        return NearestCentroid()
    if name == "lda":
        return LinearDiscriminantAnalysis()
    if name == "qda":
        return QuadraticDiscriminantAnalysis(reg_param=1e-3)
    if name == "hgb":
        return HistGradientBoostingClassifier(max_iter=100, random_state=np.random.default_rng(seed).integers(2**31))
    raise KeyError(f"unknown baseline {name!r}; known: {', '.join(BASELINES)}")


def hold(pred: NDArray[Any], idx: NDArray[np.int64], n: int) -> NDArray[Any]:
    """Per-sample labels from predictions at sample indices ``idx`` (ascending): each holds until the next."""
    pos = np.clip(np.searchsorted(idx, np.arange(n), side="right") - 1, 0, idx.size - 1)
    return pred[pos]
