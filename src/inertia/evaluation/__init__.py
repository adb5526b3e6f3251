"""Evaluation layer: protocols (items, folds, metric, grid), nested cross-validation on tpcp, result tables.

Floor: above :mod:`inertia.datasets` and :mod:`inertia.orientation`, below the applications. It loads data only
through :mod:`inertia.datasets`. See docs/evaluation.md.
"""

from inertia.evaluation.crossval import FoldResult, ItemDataset, NestedResult, nested_cross_validate
from inertia.evaluation.folds import FOLD_KINDS, FoldRule, alternating_within_groups
from inertia.evaluation.protocol import Protocol
from inertia.evaluation.results import ResultTable

__all__ = [
    "FOLD_KINDS",
    "FoldResult",
    "FoldRule",
    "ItemDataset",
    "NestedResult",
    "Protocol",
    "ResultTable",
    "alternating_within_groups",
    "nested_cross_validate",
]
