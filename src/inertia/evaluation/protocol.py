"""A protocol: which dataset items, which folds, which metric and which parameter grid.

Items come through :mod:`inertia.datasets` (``items``/``load_item``); a protocol never globs files itself.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from typing import Any

from inertia.datasets import Item, items, load_item
from inertia.evaluation.crossval import ItemDataset
from inertia.evaluation.folds import FoldRule

__all__ = ["Protocol"]


@dataclass(frozen=True)
class Protocol:
    """What an evaluation runs on and how it is scored.

    Parameters
    ----------
    dataset
        A dataset name of :mod:`inertia.datasets` (``"broad"``, ``"dsads"``, ...).
    facts
        Item filters, as for :func:`inertia.datasets.items` (``{"rig": "tstick"}``).
    folds
        The fold rule (:class:`~inertia.evaluation.folds.FoldRule`).
    metric
        The metric's name (with its unit in the name, e.g. ``total_rmse_deg``).
    minimize
        Lower is better (an error) when true.
    grid
        Parameter name -> candidate values, tuned inside the training folds only.
    """

    dataset: str
    facts: Mapping[str, Any] = field(default_factory=dict)
    folds: FoldRule = field(default_factory=FoldRule)
    metric: str = "score"
    minimize: bool = True
    grid: Mapping[str, Sequence[Any]] = field(default_factory=dict)

    def items(self, home: str | PathLike[str] | None = None) -> list[Item]:
        """The protocol's items in the data home (sorted), through :func:`inertia.datasets.items`."""
        return items(self.dataset, home, **dict(self.facts))

    def load(self, home: str | PathLike[str] | None = None) -> Iterator[tuple[Item, Any]]:
        """Yield ``(item, what its reader returns)`` for every item."""
        for it in self.items(home):
            yield it, load_item(it)

    def dataset_of(self, chosen: Sequence[Item]) -> ItemDataset:
        """The tpcp dataset over ``chosen`` items (name and facts)."""
        return ItemDataset([it.key for it in chosen], [dict(it.facts) for it in chosen])

    def splitter(self, chosen: Sequence[Item]) -> tuple[Any, Any]:
        """The scikit-learn splitter and ``groups`` for ``chosen`` items (see :meth:`FoldRule.splitter`)."""
        return self.folds.splitter([it.key for it in chosen], [it.facts for it in chosen])
