"""UPDRS leg-agility score 0-4 (thesis Table 4.1) as explicit rules, and a trainable scorer.

Table 4.1 names five observations; each becomes a rule with written thresholds on the variables of
:mod:`inertia.legagility.features`, and the score is the highest any rule gives (``rule`` names every rule that
gives it). The thresholds were fixed when this module was written, before any evaluation seed was run
(docs/legagility.md names the tuning and evaluation seeds); the simulator's true scores come from the same
rules applied to its true events.

| rule | 0 | 1 | 2 | 3 | 4 |
|---|---|---|---|---|---|
| amplitude (decrement onset) | none | >= 8 (near the end) | 4-7 (midway) | 2-3 (after first tap) | mean Θ < 8° |
| slowing (median D last 3 / first 3) | < 1.1 | [1.1, 1.3) slight | [1.3, 1.6) mild | >= 1.6 moderate | - |
| hesitations | 0 | >= 1 | - | - | - |
| interruptions (pauses 0.5-2 s) | 0 | 1-2 | 3-5 | >= 6 | - |
| freezing (pauses >= 2 s) | 0 | - | - | >= 1 | - |

Table 4.1's score 4 for interruptions ("always") and slowing ("severe") has no measurable threshold of its own
here: a task that is always interrupted or severely slowed has a minimal amplitude or no repetitions left, which
the amplitude rule scores 4. Fewer than three repetitions found with movement present also score 4 (the task is
"minimal or null"); no movement at all gives no score.

:class:`UpdrsScorer` learns the same mapping from labelled sessions (variables -> clinicians' scores): a
scikit-learn estimator over the rows of :data:`FEATURES`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.multiclass import unique_labels
from sklearn.utils.validation import check_is_fitted, validate_data

from inertia.legagility.results import UpdrsEstimate

__all__ = ["FEATURES", "MINIMAL_THETA_DEG", "UpdrsScorer", "features_row", "score_leg"]

MINIMAL_THETA_DEG = 8.0
FEATURES = ("Theta_mean_deg", "Omega_mean_deg_s", "decrement_onset", "slowing_ratio", "hesitations",
            "interruptions", "freezing")
"""The variables (columns of ``X``) :class:`UpdrsScorer` learns from."""


def _amplitude(v: Mapping[str, Any]) -> tuple[int, str]:
    if v.get("n_repetitions", 0) < 3:
        return 4, f"only {v.get('n_repetitions', 0)} repetition(s): minimal or null"
    if v["Theta_mean_deg"] < MINIMAL_THETA_DEG:
        return 4, f"mean amplitude {v['Theta_mean_deg']:.1f} deg < {MINIMAL_THETA_DEG:g}: always minimal"
    k = int(v["decrement_onset"])
    if k == 0:
        return 0, "amplitude nearly constant"
    if k <= 3:
        return 3, f"amplitude decrements after the first tap (from repetition {k})"
    if k <= 7:
        return 2, f"amplitude decrements midway (from repetition {k})"
    return 1, f"amplitude decrements near the end (from repetition {k})"


def _slowing(v: Mapping[str, Any]) -> tuple[int, str]:
    s = float(v["slowing_ratio"])
    if not np.isfinite(s) or s < 1.1:
        return 0, f"no slowing (duration ratio {s:.2f})"
    if s < 1.3:
        return 1, f"slight slowing (duration ratio {s:.2f})"
    if s < 1.6:
        return 2, f"mild slowing (duration ratio {s:.2f})"
    return 3, f"moderate slowing (duration ratio {s:.2f})"


def _hesitations(v: Mapping[str, Any]) -> tuple[int, str]:
    h = int(v["hesitations"])
    return (1, f"{h} hesitation(s)") if h >= 1 else (0, "no hesitation")


def _interruptions(v: Mapping[str, Any]) -> tuple[int, str]:
    i = int(v["interruptions"])
    score = 0 if i == 0 else 1 if i <= 2 else 2 if i <= 5 else 3
    return score, f"{i} interruption(s)"


def _freezing(v: Mapping[str, Any]) -> tuple[int, str]:
    f = int(v["freezing"])
    return (3, f"{f} freezing episode(s)") if f >= 1 else (0, "no freezing")


RULES = {"amplitude": _amplitude, "slowing": _slowing, "hesitations": _hesitations,
         "interruptions": _interruptions, "freezing": _freezing}


def score_leg(variables: Mapping[str, Any]) -> UpdrsEstimate:
    """The Table 4.1 score of one leg from its variables (:func:`inertia.legagility.features.leg_variables`)."""
    reasons = {name: {"score": s, "why": why} for name, (s, why) in ((n, f(variables)) for n, f in RULES.items())}
    score = max(int(r["score"]) for r in reasons.values())
    if score == 0:
        return UpdrsEstimate(score=0, rule="no rule fired: regular, constant movement", reasons=reasons)
    fired = "; ".join(f"{n}: {r['why']}" for n, r in reasons.items() if r["score"] == score)
    return UpdrsEstimate(score=score, rule=fired, reasons=reasons)


def features_row(variables: Mapping[str, Any]) -> list[float]:
    """One row of ``X`` for :class:`UpdrsScorer` (the :data:`FEATURES` of a leg, NaN as 0)."""
    return [float(np.nan_to_num(variables.get(k, 0.0))) for k in FEATURES]


class UpdrsScorer(ClassifierMixin, BaseEstimator):
    """A trainable UPDRS scorer: leg variables (rows of :data:`FEATURES`) -> clinicians' scores.

    Parameters
    ----------
    estimator : a scikit-learn classifier, default a standardised multinomial logistic regression.

    Attributes
    ----------
    classes_ : the scores seen in ``fit``.
    model_ : the fitted classifier.
    """

    def __init__(self, estimator: Any = None) -> None:
        self.estimator = estimator

    def fit(self, X: Any, y: Any) -> UpdrsScorer:
        X, y = validate_data(self, X, y)
        self.classes_ = unique_labels(y)
        base = self.estimator if self.estimator is not None else make_pipeline(
            StandardScaler(), LogisticRegression(max_iter=1000))
        self.model_ = clone(base).fit(X, y)
        return self

    def predict(self, X: Any) -> np.ndarray:
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        return self.model_.predict(X)

    def predict_proba(self, X: Any) -> np.ndarray:
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        return self.model_.predict_proba(X)
