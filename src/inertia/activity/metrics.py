"""Classification metrics of thesis ch. 3.2.1: the weighted F1 score and its per-class parts.

``F1w = sum_a (n_a / N) F1_a`` (the printed equation's factor 2 is F1's own ``2 prec rec / (prec + rec)``), over the
samples of a defined activity: null (undefined, transition, unlabelled) samples are left out, as the thesis does
(its footnote 1); a labelled sample classified null counts as a miss of its class. ``f1_weighted_with_null``
scores null as a class of its own, over every sample. Computed with scikit-learn's
``precision_recall_fscore_support`` and ``confusion_matrix``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from sklearn.metrics import confusion_matrix, precision_recall_fscore_support

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["NULL", "ClassificationReport", "classification_report", "f1_weighted"]

NULL = "null"
"""The label of undefined samples (and of 'nothing detected')."""


@dataclass
class ClassificationReport(ResultMixin):
    """Per-sample scores of one classification.

    Attributes
    ----------
    f1_weighted
        Weighted F1 over labelled samples (null excluded), in [0, 1].
    f1_weighted_with_null
        Weighted F1 with null as a class, over every sample.
    per_class
        Class -> ``{"precision", "recall", "f1", "support"}`` (labelled samples; null's row is with null).
    labels
        The confusion matrix's labels (the classes, then ``"null"``).
    confusion
        ``(k, k)`` counts, rows true, columns predicted.
    n_samples, n_null
        Samples scored, of them null in the truth.
    subjects
        The subjects of the samples.
    """

    f1_weighted: float = 0.0
    f1_weighted_with_null: float = 0.0
    per_class: dict[str, dict[str, float]] = field(default_factory=dict)
    labels: list[str] = field(default_factory=list)
    confusion: list[list[int]] = field(default_factory=list)
    n_samples: int = 0
    n_null: int = 0
    subjects: list[str] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """The CLI's JSON: ``f1_weighted``, ``f1_weighted_with_null``, ``per_class``, ``confusion``, ..."""
        return {"f1_weighted": self.f1_weighted, "f1_weighted_with_null": self.f1_weighted_with_null,
                "per_class": self.per_class, "confusion": {"labels": self.labels, "matrix": self.confusion},
                "n_samples": self.n_samples, "n_null": self.n_null, "subjects": self.subjects}


def _as_str(y: ArrayLike) -> np.ndarray:
    a = np.asarray(y, dtype=object)
    return np.array([NULL if v is None or v == "" or v == NULL else str(v) for v in a], dtype=object)


def f1_weighted(y_true: ArrayLike, y_pred: ArrayLike, *, with_null: bool = False) -> float:
    """Weighted F1 (ch. 3.2.1); ``""``/``None``/``"null"`` are null, left out unless ``with_null``."""
    t, p = _as_str(y_true), _as_str(y_pred)
    if t.shape != p.shape:
        raise ValidationError(f"y_true and y_pred differ in shape: {t.shape} vs {p.shape}")
    if not with_null:
        keep = t != NULL
        t, p = t[keep], p[keep]
    classes = sorted(set(t.tolist()))
    if not classes:
        return float("nan")
    _, _, f, s = precision_recall_fscore_support(t, p, labels=classes, zero_division=0)
    return float(np.sum(f * s) / np.sum(s))


def classification_report(y_true: ArrayLike, y_pred: ArrayLike, subjects: ArrayLike | None = None
                          ) -> ClassificationReport:
    """The :class:`ClassificationReport` of per-sample labels (null: ``""``, ``None`` or ``"null"``)."""
    t, p = _as_str(y_true), _as_str(y_pred)
    if t.shape != p.shape:
        raise ValidationError(f"y_true and y_pred differ in shape: {t.shape} vs {p.shape}")
    classes = sorted(set(t[t != NULL].tolist()) | set(p[p != NULL].tolist()))
    labelled = t != NULL
    pr, rc, f, s = precision_recall_fscore_support(t[labelled], p[labelled], labels=classes, zero_division=0)
    per = {c: {"precision": float(pr[i]), "recall": float(rc[i]), "f1": float(f[i]), "support": int(s[i])}
           for i, c in enumerate(classes)}
    labels = [*classes, NULL]
    cm = confusion_matrix(t, p, labels=labels)
    subj = sorted(set(np.asarray(subjects).astype(str).tolist())) if subjects is not None else []
    return ClassificationReport(f1_weighted(t, p), f1_weighted(t, p, with_null=True), per, labels,
                                cm.astype(int).tolist(), int(t.size), int((~labelled).sum()), subj)
