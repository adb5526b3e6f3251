"""Fold rules of the evaluation protocols, built on scikit-learn's splitters.

A fold rule turns the facts of a dataset's items (subject, group, trial) into a scikit-learn cross-validator and
the ``groups`` it splits on, so that :func:`inertia.evaluation.crossval.nested_cross_validate` (through tpcp) and
the applications' protocols use one splitter each instead of writing their own.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from sklearn.model_selection import BaseCrossValidator, LeaveOneGroupOut, PredefinedSplit

from inertia.core.errors import ValidationError

__all__ = ["FOLD_KINDS", "FoldRule", "alternating_within_groups"]

FOLD_KINDS = ("leave_one_subject_out", "leave_one_group_out", "within_subject", "predefined")


@dataclass(frozen=True)
class FoldRule:
    """Which folds a protocol scores on.

    Parameters
    ----------
    kind
        ``"leave_one_subject_out"`` (one fold per value of the ``subject`` fact), ``"leave_one_group_out"`` (one
        fold per value of ``by``), ``"within_subject"`` (every subject's items split into ``n_splits`` folds, each
        fold holding part of every subject) or ``"predefined"`` (``assignment`` maps item name to fold index).
    by
        The fact that defines the groups (``subject`` for the subject rules).
    n_splits
        Folds of ``within_subject``.
    assignment
        ``predefined`` only: item name -> fold index (0, 1, ...).
    """

    kind: str = "leave_one_subject_out"
    by: str = "subject"
    n_splits: int = 2
    assignment: Mapping[str, int] | None = None

    def __post_init__(self) -> None:
        if self.kind not in FOLD_KINDS:
            raise ValidationError(f"fold kind {self.kind!r} is not one of {', '.join(FOLD_KINDS)}")
        if self.kind == "predefined" and not self.assignment:
            raise ValidationError("a predefined fold rule needs assignment={item name: fold index}")
        if self.kind == "within_subject" and self.n_splits < 2:
            raise ValidationError(f"within_subject needs n_splits >= 2, got {self.n_splits}")

    def splitter(self, names: Sequence[str], facts: Sequence[Mapping[str, Any]]
                 ) -> tuple[BaseCrossValidator | Any, np.ndarray | None]:
        """The scikit-learn splitter and the ``groups`` array for items ``names`` with their ``facts``.

        Returns
        -------
        splitter, groups
            ``groups`` is ``None`` for a predefined split (its folds are in the splitter itself).
        """
        if self.kind == "predefined":
            missing = [n for n in names if n not in self.assignment]  # type: ignore[operator]
            if missing:
                raise ValidationError(f"predefined folds name no fold for: {', '.join(missing)}")
            return PredefinedSplit([self.assignment[n] for n in names]), None  # type: ignore[index]
        key = "subject" if self.kind != "leave_one_group_out" else self.by
        groups = np.asarray([str(f.get(key)) for f in facts])
        if self.kind == "within_subject":
            return PredefinedSplit(_within(groups, self.n_splits)), None
        if len(set(groups)) < 2:
            raise ValidationError(f"{self.kind} needs items of at least 2 values of {key!r}, got {sorted(set(groups))}")
        return LeaveOneGroupOut(), groups


def _within(groups: np.ndarray, n_splits: int) -> list[int]:
    """Fold index per item: each subject's items dealt round-robin over ``n_splits`` folds (in item order)."""
    seen: dict[str, int] = {}
    out = []
    for g in groups:
        out.append(seen.get(g, 0) % n_splits)
        seen[g] = seen.get(g, 0) + 1
    return out


def alternating_within_groups(groups: Mapping[str, str], order: Sequence[str] = ("undisturbed", "disturbed")
                              ) -> dict[str, int]:
    """Two folds (0 = A, 1 = B) dealt alternately within each group, items sorted by name (BROAD's rule).

    Groups named in ``order`` come first, then the items of every other group pooled; the result is a
    ``predefined`` assignment (in that order).
    """
    out: dict[str, int] = {}
    pools = [[n for n, g in groups.items() if g == grp] for grp in order]
    pools.append([n for n, g in groups.items() if g not in order])
    for pool in pools:
        for i, n in enumerate(sorted(pool)):
            out[n] = i % 2
    return out

