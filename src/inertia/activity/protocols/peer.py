"""acti-motus against the thesis's classifier on DSADS (issue 16): the same units, the same folds.

Leave one subject out over the DSADS subjects present. acti-motus (:mod:`inertia.activity.peers.acti_motus`) is
rule-based and trains nothing; from each fold's training subjects it gets only the rotation of the thigh unit
(the leg unit, DSADS's ``right_leg``) and of the torso unit into its axis convention, found from their standing,
sitting and lying samples. The thesis's classifier and the baselines are trained on the same training subjects
and the same units (``torso+<leg>``, and the leg alone), exactly as :func:`~inertia.activity.experiment.
run_experiment` does. Every method is scored on the same test subject's samples by the weighted F1 (null
excluded; a labelled sample a method leaves null is a miss).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from os import PathLike

import numpy as np

from inertia.activity.experiment import run_experiment
from inertia.activity.metrics import f1_weighted
from inertia.activity.peers.acti_motus import classify_acti_motus, thigh_axes, trunk_axes
from inertia.activity.protocols.data import load_dsads
from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

__all__ = ["PeerComparison", "run_acti_motus_dsads"]


@dataclass
class PeerComparison(ResultMixin):
    """Per-fold weighted F1 of a peer and of inertia's methods on the same folds.

    Attributes
    ----------
    peer
        The peer's name and version.
    units
        The DSADS units used (``["torso", "right_leg"]``).
    scores
        ``scores[method][subject]`` = F1w (null excluded). Methods: ``acti_motus`` (thigh + trunk),
        ``acti_motus_thigh`` (thigh only), ``threshold``/baselines on ``torso+<leg>`` and ``<algorithm>@<leg>``
        on the leg alone.
    epochs
        ``epochs[subject][activity]``: acti-motus's 1 s epochs per activity of its own (thigh + trunk).
    axes
        ``axes[subject] = {"thigh": R, "trunk": R}``: the rotations found from the fold's training subjects.
    notes
        What was done, and acti-motus's warnings.
    """

    peer: str = ""
    units: list[str] = field(default_factory=list)
    scores: dict[str, dict[str, float]] = field(default_factory=dict)
    epochs: dict[str, dict[str, int]] = field(default_factory=dict)
    axes: dict[str, dict[str, list[list[float]]]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    def mean(self, method: str) -> float:
        """Mean F1w over the folds."""
        return float(np.mean(list(self.scores[method].values())))


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return f"acti-motus {version('acti-motus')}"
    except PackageNotFoundError:
        return "acti-motus"


def run_acti_motus_dsads(data_dir: str | PathLike[str] | None = None, subjects: Sequence[str | int] | None = None,
                         *, leg: str = "right_leg", algorithms: Sequence[str] = ("threshold", "knn1", "knn3", "ncc",
                                                                                  "lda", "qda"),
                         threshold_params: dict | None = None,
                         progress: Callable[[int, int], None] | None = None) -> PeerComparison:
    """acti-motus and inertia's classifiers, leave one DSADS subject out, on the torso and ``leg`` units."""
    if leg not in ("right_leg", "left_leg"):
        raise ValidationError(f"leg must be right_leg or left_leg, got {leg!r}")
    recs = load_dsads(data_dir, subjects)
    if len(recs) < 2:
        raise ValidationError("leave-one-subject-out needs at least 2 DSADS subjects")
    say = progress or (lambda _d, _t: None)
    total = len(recs) + 1
    res = PeerComparison(_version(), ["torso", leg])
    for m in ("acti_motus", "acti_motus_thigh"):
        res.scores[m] = {}
    say(0, total)
    for k, test in enumerate(recs):
        train = [r for r in recs if r is not test]

        def pooled(node: str, label: str, train=train) -> np.ndarray:
            return np.concatenate([r.acc[node][r.labels == label] for r in train])

        r_th = thigh_axes(pooled(leg, "stand"), pooled(leg, "sit"))
        r_tr = trunk_axes(pooled("torso", "stand"), pooled("torso", "lie"))
        res.axes[test.subject] = {"thigh": r_th.tolist(), "trunk": r_tr.tolist()}
        both = classify_acti_motus(test.acc[leg], test.rate_hz, thigh_rotation=r_th, trunk=test.acc["torso"],
                                   trunk_rotation=r_tr)
        alone = classify_acti_motus(test.acc[leg], test.rate_hz, thigh_rotation=r_th)
        res.scores["acti_motus"][test.subject] = f1_weighted(test.labels, both.labels)
        res.scores["acti_motus_thigh"][test.subject] = f1_weighted(test.labels, alone.labels)
        acts, counts = np.unique(both.epochs, return_counts=True)
        res.epochs[test.subject] = {str(a): int(c) for a, c in zip(acts, counts, strict=True)}
        res.notes += [f"fold {test.subject}: acti-motus: {m}" for m in dict.fromkeys(both.notes + alone.notes)]
        say(k + 1, total)
    ours = run_experiment(recs, protocol="loso", nodes=["torso", leg], algorithms=tuple(algorithms),
                          configs={"torso+" + leg: ["torso", leg], leg: [leg]}, nested=False,
                          threshold_params=threshold_params)
    for algo, byc in ours.scores.items():
        res.scores[algo] = dict(byc["torso+" + leg])
        res.scores[f"{algo}@{leg}"] = dict(byc[leg])
    say(total, total)
    res.notes.insert(0, f"DSADS subjects {', '.join(r.subject for r in recs)}, 25 Hz, leave one subject out; units "
                        f"torso and {leg} (acti-motus's trunk and thigh; it resamples to 30 Hz itself); classes sit "
                        "(a01), stand (a02), lie (a03, a04), walk (a09-a11); acti-motus walk/slow-walk/fast-walk/"
                        "stairs/run -> walk, stand/shuffle -> stand, sit, lie, others null")
    res.notes += [n for n in ours.notes if "main axes" in n]
    return res
