"""Robustness to rotational noise (thesis ch. 3.3.4, fig. 3.9): F1w as every node's sensor is rotated by theta.

The dev-feature is invariant to a rotation (it uses the norm) and the p-feature to one about the main axis, so
the thesis rotates about the two other sensor axes (its x and z, its main axis being y). Here each node's
acceleration of the test subject is rotated by ``theta`` about one of the two sensor axes perpendicular to the
main axis the training found (DSADS: main axis x, so y and z), one axis at a time; the classifier is trained on
the unrotated training subjects (leave one subject out). The admissible range for a minimum F1w is the widest
interval of angles around 0 whose every tested angle keeps the mean F1w at or above it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from inertia.activity._threshold import ThresholdClassifier
from inertia.activity.experiment import _node_features, _predict_thr
from inertia.activity.features import FeatureTable, feature_table
from inertia.activity.metrics import f1_weighted
from inertia.core.results import ResultMixin

__all__ = ["RobustnessResult", "admissible_range", "rotational_noise"]


@dataclass
class RobustnessResult(ResultMixin):
    """Mean F1w over test subjects per rotation axis and angle.

    Attributes
    ----------
    nodes
        The configuration.
    angles_deg
        The angles tested (deg).
    f1_weighted
        Axis name (``"y"``, ``"z"``) -> mean F1w per angle.
    per_subject
        Axis -> subject -> F1w per angle.
    """

    nodes: list[str] = field(default_factory=list)
    angles_deg: list[float] = field(default_factory=list)
    f1_weighted: dict[str, list[float]] = field(default_factory=dict)
    per_subject: dict[str, dict[str, list[float]]] = field(default_factory=dict)


def _rot(axis: str, theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    k = "xyz".index(axis)
    i, j = [m for m in range(3) if m != k]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def rotational_noise(recordings: Sequence, nodes: Sequence[str], angles_deg: Sequence[float], *,
                     axes: Sequence[str] = ("y", "z"), threshold_params: dict | None = None,
                     progress: Callable[[int, int], None] | None = None) -> RobustnessResult:
    """Leave-one-subject-out F1w with the test subject's sensors rotated by each angle about each axis."""
    recs = list(recordings)
    res = RobustnessResult(list(nodes), [float(a) for a in angles_deg], {a: [] for a in axes},
                           {a: {} for a in axes})
    say = progress or (lambda _d, _t: None)
    for k, test in enumerate(recs):
        train = [r for r in recs if r is not test]
        nf = _node_features(train, nodes)
        tr = FeatureTable.concat([feature_table(r.acc, r.rate_hz, nf, labels=r.labels, subject=r.subject)
                                  for r in train])
        model = ThresholdClassifier(rate_hz=tr.rate_hz, feature_kinds=tr.kinds, null_label="",
                                    **dict(threshold_params or {})).fit(tr.values, tr.labels, groups=tr.subject)
        for ax in axes:
            scores = []
            for a in angles_deg:
                r = _rot(ax, np.deg2rad(a))
                acc = {n: test.acc[n] @ r.T for n in nodes}
                te = feature_table(acc, test.rate_hz, nf, labels=test.labels, subject=test.subject)
                scores.append(f1_weighted(te.labels, _predict_thr(model, te)))
            res.per_subject[ax][test.subject] = scores
        say(k + 1, len(recs))
    for ax in axes:
        res.f1_weighted[ax] = np.mean(list(res.per_subject[ax].values()), axis=0).tolist()
    return res


def admissible_range(res: RobustnessResult, axis: str, minimum: float = 0.7) -> tuple[float, float] | None:
    """The widest interval of tested angles around 0 (deg) whose every angle keeps the mean F1w >= ``minimum``."""
    ang = np.asarray(res.angles_deg)
    f = np.asarray(res.f1_weighted[axis])
    order = np.argsort(ang)
    ang, f = ang[order], f[order]
    i0 = int(np.argmin(np.abs(ang)))
    if f[i0] < minimum:
        return None
    lo = hi = i0
    while lo > 0 and f[lo - 1] >= minimum:
        lo -= 1
    while hi < ang.size - 1 and f[hi + 1] >= minimum:
        hi += 1
    return float(ang[lo]), float(ang[hi])
