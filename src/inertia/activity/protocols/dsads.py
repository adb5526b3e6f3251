"""DSADS protocols (issue 15): within-subject and leave-one-subject-out, every configuration and algorithm.

Items come through :mod:`inertia.datasets` (``list_items``); the folds are the evaluation layer's
:class:`~inertia.evaluation.folds.FoldRule` (leave one subject out over the subjects present).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from os import PathLike

from inertia.activity.experiment import ExperimentResult, run_experiment
from inertia.activity.protocols.data import DSADS_NODES, load_dsads
from inertia.evaluation.folds import FoldRule

__all__ = ["run_dsads"]


def run_dsads(protocol: str = "loso", data_dir: str | PathLike[str] | None = None,
              subjects: Sequence[str | int] | None = None, *, threshold_params: dict | None = None,
              algorithms: Sequence[str] | None = None,
              progress: Callable[[int, int], None] | None = None) -> ExperimentResult:
    """Run ``protocol`` (``"loso"`` | ``"within"``) on DSADS's 5 units, 4 classes (sit, stand, lie, walk)."""
    recs = load_dsads(data_dir, subjects)
    if protocol == "loso":  # the fold rule checks that the subjects allow it (>= 2)
        FoldRule("leave_one_subject_out").splitter([r.subject for r in recs], [{"subject": r.subject} for r in recs])
    kw = {} if algorithms is None else {"algorithms": tuple(algorithms)}
    res = run_experiment(recs, protocol=protocol, nodes=DSADS_NODES, threshold_params=threshold_params,
                         progress=progress, **kw)
    res.notes.insert(0, f"DSADS subjects {', '.join(r.subject for r in recs)}; 25 Hz; classes sit (a01), "
                        "stand (a02), lie (a03, a04), walk (a09, a10, a11)")
    return res
