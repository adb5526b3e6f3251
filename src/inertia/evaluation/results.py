"""Result tables of the evaluation protocols: JSON round trip, Markdown, pandas and a figure.

The ``to_dict``/``from_dict``/``to_json``/``from_json`` methods are written as the project's shared result mixin
will provide them (plain dataclass fields), so switching to ``inertia.core.results.ResultMixin`` is one line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from inertia.core.errors import ValidationError
from inertia.core.results import ResultMixin

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["ResultTable"]

Cell = float | int | str | None


@dataclass
class ResultTable(ResultMixin):
    """Rows of named columns (a method per row, a metric per column), with the units in ``units``.

    Parameters
    ----------
    columns
        Column names, the first one the row label (e.g. ``method``).
    rows
        One list of cells per row, in column order; ``None`` where a value does not apply.
    title
        One line saying what the table holds and how it was produced.
    units
        Column -> unit (``"deg"``, ``"samples/s"``).
    """

    columns: list[str]
    rows: list[list[Cell]]
    title: str = ""
    units: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        bad = [i for i, r in enumerate(self.rows) if len(r) != len(self.columns)]
        if bad:
            raise ValidationError(f"result table rows {bad} do not have {len(self.columns)} cells (columns "
                                  f"{self.columns})")

    def to_markdown(self, digits: int = 2) -> str:
        """A Markdown table, numbers with ``digits`` decimals, ``–`` for a missing value."""
        def cell(c: Cell) -> str:
            if c is None or (isinstance(c, float) and not math.isfinite(c)):
                return "–"
            return f"{c:.{digits}f}" if isinstance(c, float) else str(c)

        head = [f"{c} ({self.units[c]})" if c in self.units else c for c in self.columns]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(cell(c) for c in r) + " |" for r in self.rows]
        return (self.title + "\n\n" if self.title else "") + "\n".join(lines) + "\n"

    def to_pandas(self) -> pd.DataFrame:
        """A DataFrame indexed by the first column (needs pandas, the ``pandas`` extra)."""
        import pandas as pd

        return pd.DataFrame(self.rows, columns=self.columns).set_index(self.columns[0])

    def plot(self, column: str, *, ax: Axes | None = None) -> Figure:
        """Horizontal bars of ``column`` per row; returns the Figure (no pyplot state is kept)."""
        from matplotlib.figure import Figure

        if column not in self.columns:
            raise ValidationError(f"no column {column!r} in the table; columns: {', '.join(self.columns)}")
        j = self.columns.index(column)
        labels = [str(r[0]) for r in self.rows]
        vals = [float("nan") if r[j] is None else float(r[j]) for r in self.rows]  # type: ignore[arg-type]
        if ax is None:
            fig = Figure(figsize=(6.0, 0.3 * len(labels) + 1.2), layout="constrained")
            ax = fig.add_subplot()
        ax.barh(labels, vals)
        ax.invert_yaxis()
        ax.set_xlabel(f"{column} ({self.units[column]})" if column in self.units else column)
        ax.set_title(self.title[:80])
        return ax.figure  # type: ignore[return-value]
