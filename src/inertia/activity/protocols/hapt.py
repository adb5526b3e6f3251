"""HAPT protocol (issue 15): leave-one-user-out on continuous streams with their postural transitions.

One waist phone (node ``phone``, both features); transitions and unlabelled samples are null; the weighted F1 is
reported without (the thesis's rule) and with null as a class.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from os import PathLike

from inertia.activity.experiment import ExperimentResult, run_experiment
from inertia.activity.protocols.data import load_hapt

__all__ = ["run_hapt"]


def run_hapt(data_dir: str | PathLike[str] | None = None, subjects: Sequence[str | int] | None = None, *,
             threshold_params: dict | None = None, algorithms: Sequence[str] | None = None,
             progress: Callable[[int, int], None] | None = None) -> ExperimentResult:
    """Leave-one-user-out over the HAPT users present (no nested choice: one node, one configuration)."""
    recs = load_hapt(data_dir, subjects)
    kw = {} if algorithms is None else {"algorithms": tuple(algorithms)}
    res = run_experiment(recs, protocol="loso", nodes=["phone"], threshold_params=threshold_params,
                         nested=False, progress=progress, **kw)
    res.notes.insert(0, f"HAPT users {', '.join(r.subject for r in recs)}; 50 Hz; walk = walking, upstairs, "
                        "downstairs; transitions and unlabelled samples null")
    return res
