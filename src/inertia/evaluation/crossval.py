"""Cross-validation with nested tuning, on tpcp (``Dataset``, ``Pipeline``, ``GridSearch``, ``cross_validate``).

Nothing is chosen on a test fold: for every outer fold, tpcp's ``GridSearch`` scores every grid point on the
training items only and keeps the best (the inner choice), and the outer fold is scored once with that choice.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

try:
    import pandas as pd
    from sklearn.model_selection import ParameterGrid
    from tpcp import Dataset, Pipeline
    from tpcp.optimize import GridSearch
    from tpcp.validate import Scorer, cross_validate
except ImportError as _exc:  # the evaluation layer is an extra
    raise ValidationError(f"inertia.evaluation needs tpcp ({_exc}): pip install 'inertia[evaluation]'") from None

__all__ = ["FoldResult", "ItemDataset", "NestedResult", "nested_cross_validate"]


class ItemDataset(Dataset):
    """A tpcp dataset over named items: one row per item, its facts as further columns.

    Parameters
    ----------
    names
        Item names (unique), e.g. :attr:`inertia.datasets.Item.key` or a trial name.
    facts
        Optional facts per item (``{"subject": 3, "group": "disturbed"}``), same order as ``names``.
    """

    def __init__(self, names: Sequence[str] = (), facts: Sequence[Mapping[str, Any]] | None = None, *,
                 groupby_cols: Any = None, subset_index: Any = None) -> None:
        self.names = names
        self.facts = facts
        super().__init__(groupby_cols=groupby_cols, subset_index=subset_index)

    def create_index(self) -> pd.DataFrame:
        """One row per item: ``item`` then the facts' columns."""
        rows = [{"item": n, **(self.facts[i] if self.facts else {})} for i, n in enumerate(self.names)]
        return pd.DataFrame(rows, columns=None if rows else ["item"])

    @property
    def item(self) -> str:
        """The name of the single item of this subset."""
        self.assert_is_single(None, "item")
        return str(self.index["item"].iloc[0])


@dataclass
class FoldResult(ResultMixin):
    """One outer fold: what was chosen on its training items and what it scored on its test items."""

    train: list[str]
    test: list[str]
    chosen: dict[str, Any]
    test_scores: dict[str, float]
    """item -> metric on that test item, with the chosen parameters."""


@dataclass
class NestedResult(ResultMixin):
    """Every outer fold of :func:`nested_cross_validate`; ``scores`` joins the folds' test scores."""

    metric: str
    minimize: bool
    folds: list[FoldResult] = field(default_factory=list)

    @property
    def scores(self) -> dict[str, float]:
        """item -> test score, every item scored exactly once (by the fold that held it out)."""
        return {k: v for f in self.folds for k, v in f.test_scores.items()}

    @property
    def mean(self) -> float:
        """Mean test score over the items (NaN when none)."""
        vals = list(self.scores.values())
        return float(np.mean(vals)) if vals else float("nan")


def _scorer(score: Callable[[Pipeline, ItemDataset], float], metric: str) -> Scorer:
    def named(pipeline: Pipeline, datapoint: ItemDataset) -> dict[str, float]:
        return {metric: float(score(pipeline, datapoint))}

    return Scorer(named, progress_bar=False)


def nested_cross_validate(pipeline: Pipeline, dataset: ItemDataset, grid: Mapping[str, Sequence[Any]] | ParameterGrid,
                          score: Callable[[Pipeline, ItemDataset], float], cv: Any, *, groups: Any = None,
                          metric: str = "score", minimize: bool = True) -> NestedResult:
    """Score ``pipeline`` on every outer fold of ``cv`` with the grid point chosen on that fold's training items.

    Parameters
    ----------
    pipeline
        A tpcp pipeline; ``grid`` names its parameters.
    dataset
        The items (:class:`ItemDataset`).
    grid
        Parameter name -> candidate values (or a scikit-learn ``ParameterGrid``).
    score
        ``score(pipeline, datapoint) -> float``: runs the pipeline on one item and returns the metric (units are
        the metric's, e.g. degrees).
    cv
        A scikit-learn splitter (see :class:`inertia.evaluation.folds.FoldRule`), with ``groups`` if it needs them.
    metric
        The metric's name in the results.
    minimize
        Lower is better (an error) when true, higher (an accuracy) when false.

    Returns
    -------
    NestedResult
        Per outer fold: its items, the parameters chosen on its training items and its test scores.
    """
    empty = [] if isinstance(grid, ParameterGrid) else [k for k, v in grid.items() if len(v) == 0]
    if empty or not grid:
        raise ValidationError(f"the parameter grid is empty{' for ' + ', '.join(empty) if empty else ''}: give at "
                              "least one value per parameter")
    pgrid = grid if isinstance(grid, ParameterGrid) else ParameterGrid(dict(grid))
    scorer = _scorer(score, metric)
    search = GridSearch(pipeline, pgrid, scoring=scorer, return_optimized=("-" if minimize else "") + metric,
                        progress_bar=False)
    # the splits are made here, so any scikit-learn splitter with its groups array serves (tpcp takes a list)
    splits = list(cv.split(np.zeros((len(dataset), 1)), groups=groups))
    raw = cross_validate(search, dataset, cv=splits, scoring=scorer, return_optimizer=True, progress_bar=False)
    out = NestedResult(metric=metric, minimize=minimize)
    for train, test, opt, vals in zip(raw["train__data_labels"], raw["test__data_labels"], raw["optimizer"],
                                      raw[f"test__single__{metric}"], strict=True):
        out.folds.append(FoldResult(train=[t.item for t in train], test=[t.item for t in test],
                                    chosen=dict(opt.best_params_),
                                    test_scores={t.item: float(v) for t, v in zip(test, vals, strict=True)}))
    return out
