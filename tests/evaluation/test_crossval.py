"""Nested tuning chooses on training folds only: synthetic cases where tuning on the test fold would score better."""

from __future__ import annotations

import numpy as np
import pytest
from tpcp import Pipeline

from inertia.core.errors import ValidationError
from inertia.evaluation import FoldRule, ItemDataset, nested_cross_validate

# each item's best threshold; the folds disagree, so a choice made on the test fold would score 0
BEST = {"a": 1.0, "b": 3.0, "c": 1.0, "d": 3.0, "e": 1.2, "f": 2.8}


class Threshold(Pipeline):
    """Error = |k - the item's best k|."""

    def __init__(self, k: float = 0.0) -> None:
        self.k = k

    def run(self, datapoint: ItemDataset) -> Threshold:
        self.error_ = abs(self.k - BEST[datapoint.item])
        return self


def error(pipeline: Threshold, datapoint: ItemDataset) -> float:
    return pipeline.safe_run(datapoint).error_


def test_nested_choice_is_made_on_training_items_only():
    names = list(BEST)
    folds = FoldRule("predefined", assignment={"a": 0, "c": 0, "e": 0, "b": 1, "d": 1, "f": 1})
    cv, groups = folds.splitter(names, [{}] * len(names))
    res = nested_cross_validate(Threshold(), ItemDataset(names), {"k": [1.0, 2.0, 3.0]}, error, cv,
                                groups=groups, metric="error")
    by_test = {tuple(f.test): f.chosen["k"] for f in res.folds}
    assert by_test == {("a", "c", "e"): 3.0, ("b", "d", "f"): 1.0}  # chosen on the other fold
    assert res.scores == pytest.approx({"a": 2.0, "c": 2.0, "e": 1.8, "b": 2.0, "d": 2.0, "f": 1.8})
    oracle = np.mean([min(abs(k - BEST[n]) for k in (1.0, 2.0, 3.0)) for n in names])  # tuned on the test fold
    assert res.mean == pytest.approx(17.6 / 6 - 1.0)
    assert oracle < res.mean - 1.0


def test_nested_leave_one_subject_out_with_maximised_metric():
    names = ["s1a", "s1b", "s2a", "s2b", "s3a"]
    facts = [{"subject": 1}, {"subject": 1}, {"subject": 2}, {"subject": 2}, {"subject": 3}]
    best = {"s1a": 1.0, "s1b": 1.0, "s2a": 2.0, "s2b": 2.0, "s3a": 2.0}

    class Acc(Pipeline):
        def __init__(self, k: float = 0.0) -> None:
            self.k = k

        def run(self, datapoint: ItemDataset) -> Acc:
            self.acc_ = 1.0 - abs(self.k - best[datapoint.item])
            return self

    cv, groups = FoldRule("leave_one_subject_out").splitter(names, facts)
    res = nested_cross_validate(Acc(), ItemDataset(names, facts), {"k": [1.0, 2.0]},
                                lambda p, d: p.safe_run(d).acc_, cv, groups=groups, metric="acc", minimize=False)
    chosen = {f.test[0][:2]: f.chosen["k"] for f in res.folds}
    assert (chosen["s1"], chosen["s2"]) == (2.0, 1.0)  # each the majority of the *other* subjects
    assert res.scores["s1a"] == 0.0  # subject 1 held out: the others (k = 2) chose wrong for it
    assert len(res.scores) == 5


def test_empty_grid_is_refused():
    with pytest.raises(ValidationError, match="grid is empty"):
        nested_cross_validate(Threshold(), ItemDataset(["a", "b"]), {"k": []}, error,
                              FoldRule("predefined", assignment={"a": 0, "b": 1}).splitter(["a", "b"], [{}, {}])[0])
